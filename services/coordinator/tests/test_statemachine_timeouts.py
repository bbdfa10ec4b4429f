"""Per-state and per-machine timeouts, including children that ignore preemption."""

import threading

from services.coordinator.statemachine import (
    PREEMPTED,
    TIMEOUT,
    Context,
    Event,
    FunctionState,
    StateMachine,
    UserDataView,
    run,
)
from services.coordinator.tests.test_statemachine_support import (
    Blocker,
    Stubborn,
    const,
    join_threads,
    outcome_of,
    paths,
    preempt_when_started,
)


def test_state_timeout_preempts_a_cooperative_state_and_runs_its_cancel_callback() -> None:
    cancelled = threading.Event()

    def rpc(ud: UserDataView, ctx: Context) -> str:
        with ctx.on_preempt(cancelled.set):
            ctx.wait(30)
        return "done"

    sm = StateMachine(["done"])
    sm.add("NAVIGATE", FunctionState(rpc, ["done"], timeout=0.1))
    events: list[Event] = []
    assert run(sm, listeners=[events.append]) == TIMEOUT
    assert cancelled.is_set()
    assert outcome_of(events, "ROOT/NAVIGATE").error is None


def test_timeout_wins_over_a_child_that_ignores_preemption() -> None:
    stubborn = Stubborn(timeout=0.1)
    sm = StateMachine(["done"], output_keys=["late"])
    sm.add("STUCK", stubborn)
    events: list[Event] = []
    userdata: dict[str, bool] = {}
    outcome: list[str] = []
    runner = threading.Thread(target=lambda: outcome.append(run(sm, userdata, listeners=[events.append])))
    runner.start()
    runner.join(10)
    try:
        assert outcome == [TIMEOUT]
        assert "abandoned" in outcome_of(events, "ROOT/STUCK").error
    finally:
        stubborn.release.set()
    join_threads("ROOT/STUCK")
    assert stubborn.finished.is_set()
    assert userdata == {}
    assert stubborn.write_error is not None
    assert [event.outcome for event in events if event.path == "ROOT/STUCK" and event.kind == "outcome"] == [TIMEOUT]


def test_timeout_transition_leads_to_recovery() -> None:
    sm = StateMachine(["done", "recovered"])
    sm.add("SLOW", Blocker(timeout=0.05), {TIMEOUT: "RECOVER"})
    sm.add("RECOVER", const("recovered"))
    assert run(sm) == "recovered"


def test_machine_timeout_cuts_off_a_nested_stubborn_state() -> None:
    stubborn = Stubborn()
    inner = StateMachine(["done"]).add("STUCK", stubborn)
    outer = StateMachine(["done"], timeout=0.1).add("INNER", inner)
    events: list[Event] = []
    try:
        assert run(outer, listeners=[events.append]) == TIMEOUT
    finally:
        stubborn.release.set()
    join_threads("ROOT")
    assert stubborn.finished.is_set()
    assert paths(events, "outcome") == ["ROOT"]


def test_fast_state_with_a_timeout_keeps_its_own_outcome() -> None:
    sm = StateMachine(["done"]).add("QUICK", const("done", timeout=30))
    assert run(sm) == "done"


def test_preempting_a_timed_state_reports_preempted_not_timeout() -> None:
    blocker = Blocker(timeout=30)
    sm = StateMachine(["done"]).add("WAIT", blocker)
    assert preempt_when_started(sm, [blocker.started]) == [PREEMPTED]
