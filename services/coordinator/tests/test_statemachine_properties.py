"""Property tests: random machines follow exactly the transitions their outcomes select."""

from hypothesis import given, settings
from hypothesis import strategies as st

from services.coordinator.statemachine import (
    PREEMPTED,
    CancelToken,
    Context,
    Event,
    FunctionState,
    StateMachine,
    UserDataView,
    run,
)
from services.coordinator.tests.test_statemachine_support import paths

TERMINALS = ["done", "fail"]


@st.composite
def machines(draw: st.DrawFn) -> tuple[list[dict[str, str]], list[str], int | None, bool]:
    """Transitions of a random DAG of states, each state's scripted outcome, a preempt step, and nesting."""
    size = draw(st.integers(1, 6))
    transitions = [
        {outcome: draw(st.sampled_from([f"S{j}" for j in range(i + 1, size)] + TERMINALS)) for outcome in ("a", "b")}
        for i in range(size)
    ]
    script = draw(st.lists(st.sampled_from(["a", "b"]), min_size=size, max_size=size))
    preempt_at = draw(st.one_of(st.none(), st.integers(0, size - 1)))
    return transitions, script, preempt_at, draw(st.booleans())


def _expected(transitions: list[dict[str, str]], script: list[str], preempt_at: int | None) -> tuple[list[str], str]:
    """Walk the DAG by hand: the labels entered and the final outcome."""
    label, visited = "S0", []
    while label not in TERMINALS:
        index = int(label[1:])
        visited.append(label)
        if index == preempt_at:
            return visited, PREEMPTED
        label = transitions[index][script[index]]
    return visited, label


@settings(max_examples=150, deadline=None)
@given(machines())
def test_random_machine_follows_its_transitions(case: tuple[list[dict[str, str]], list[str], int | None, bool]) -> None:
    transitions, script, preempt_at, nested = case
    token = CancelToken()

    def step(index: int) -> FunctionState:
        def execute(ud: UserDataView, ctx: Context) -> str:
            if index == preempt_at:
                token.preempt()
            return script[index]

        return FunctionState(execute, ["a", "b"])

    machine = StateMachine(TERMINALS)
    for index, table in enumerate(transitions):
        machine.add(f"S{index}", step(index), table)
    prefix = "ROOT/INNER" if nested else "ROOT"
    root = StateMachine(TERMINALS).add("INNER", machine) if nested else machine
    events: list[Event] = []
    outcome = run(root, token=token, listeners=[events.append])
    visited, expected = _expected(transitions, script, preempt_at)
    assert outcome == expected
    assert [path for path in paths(events, "enter") if path.count("/") == prefix.count("/") + 1] == [
        f"{prefix}/{label}" for label in visited
    ]
    assert len(paths(events, "enter")) == len(paths(events, "outcome"))
