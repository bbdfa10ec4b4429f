"""StateMachine: transitions, nesting, userdata remapping, validation, exceptions and preemption."""

from collections.abc import Callable

import pytest

from services.coordinator.statemachine import (
    ABORTED,
    PREEMPTED,
    CancelToken,
    Context,
    EmptyContainerError,
    Event,
    FunctionState,
    StateMachine,
    UserDataView,
    ValidationError,
    run,
)
from services.coordinator.tests.test_statemachine_support import (
    Blocker,
    const,
    outcome_of,
    paths,
    preempt_when_started,
    recorder,
    writer,
)


def test_transitions_are_followed_until_a_machine_outcome() -> None:
    sm = StateMachine(["succeeded", "failed"])
    sm.add("MOVE", const("arrived"), {"arrived": "DETECT"})
    sm.add("DETECT", const("not_found", ["found", "not_found"]), {"found": "succeeded", "not_found": "failed"})
    events: list[Event] = []
    assert run(sm, listeners=[events.append]) == "failed"
    assert paths(events, "enter") == ["ROOT", "ROOT/MOVE", "ROOT/DETECT"]


def test_start_state_can_be_chosen() -> None:
    sm = StateMachine(["a", "b"], start="B")
    sm.add("A", const("a"))
    sm.add("B", const("b"))
    assert run(sm) == "b"


def test_outcome_named_like_a_machine_outcome_ends_the_machine() -> None:
    sm = StateMachine(["succeeded"])
    sm.add("ONLY", const("succeeded"))
    assert run(sm) == "succeeded"


def test_nested_machine_outcome_drives_the_parent() -> None:
    inner = StateMachine(["found", "missing"])
    inner.add("LOOK", const("missing", ["seen", "missing"]), {"seen": "found"})
    outer = StateMachine(["done", "replan"])
    outer.add("SEARCH", inner, {"found": "done", "missing": "REPLAN"})
    outer.add("REPLAN", const("planned"), {"planned": "replan"})
    events: list[Event] = []
    assert run(outer, listeners=[events.append], label="FETCH") == "replan"
    assert paths(events, "enter") == ["FETCH", "FETCH/SEARCH", "FETCH/SEARCH/LOOK", "FETCH/REPLAN"]


def test_remapping_connects_differently_named_keys_and_writes_back_to_the_caller() -> None:
    def detect(ud: UserDataView, ctx: Context) -> str:
        ud["pose"] = (ud["target"], 1.0)
        return "found"

    def grasp(ud: UserDataView, ctx: Context) -> str:
        ud["grasped"] = ud["object_pose"][0]
        return "grasped"

    sm = StateMachine(["done"], input_keys=["object"], output_keys=["result"])
    sm.add(
        "DETECT", FunctionState(detect, ["found"], ["target"], ["pose"]),
        {"found": "GRASP"}, {"target": "object", "pose": "detected"},
    )
    sm.add(
        "GRASP", FunctionState(grasp, ["grasped"], ["object_pose"], ["grasped"]),
        {"grasped": "done"}, {"object_pose": "detected", "grasped": "result"},
    )
    userdata = {"object": "MilkBox0"}
    assert run(sm, userdata) == "done"
    assert userdata == {"object": "MilkBox0", "result": "MilkBox0"}


def test_state_cannot_read_undeclared_keys_and_the_error_names_it() -> None:
    sm = StateMachine(["done"], input_keys=["secret"])
    sm.add("NOSY", FunctionState(lambda ud, ctx: ud["secret"], ["done"]))
    events: list[Event] = []
    assert run(sm, {"secret": 1}, listeners=[events.append]) == ABORTED
    assert "ROOT/NOSY: 'secret' is not an input key" in outcome_of(events, "ROOT/NOSY").error


def test_container_scope_keeps_children_keys_private() -> None:
    sm = StateMachine(["done"])
    sm.add("WRITE", writer("scratch", 1))
    userdata: dict[str, int] = {}
    assert run(sm, userdata) == "done"
    assert userdata == {}


def test_exception_becomes_aborted_with_the_traceback_in_the_event() -> None:
    def broken(ud: UserDataView, ctx: Context) -> str:
        raise RuntimeError("gripper on fire")

    sm = StateMachine(["done"])
    sm.add("GRASP", FunctionState(broken, ["done"]))
    events: list[Event] = []
    assert run(sm, listeners=[events.append]) == ABORTED
    assert "RuntimeError: gripper on fire" in outcome_of(events, "ROOT/GRASP").error
    assert outcome_of(events, "ROOT").outcome == ABORTED


def test_aborted_can_be_handled_by_a_transition() -> None:
    sm = StateMachine(["recovered"])
    sm.add("GRASP", FunctionState(lambda ud, ctx: 1 / 0, ["done"]), {"done": "recovered", ABORTED: "RECOVER"})
    sm.add("RECOVER", const("recovered"))
    assert run(sm) == "recovered"


def test_undeclared_outcome_aborts() -> None:
    sm = StateMachine(["done"])
    sm.add("LIAR", FunctionState(lambda ud, ctx: "surprise", ["done"]))
    events: list[Event] = []
    assert run(sm, listeners=[events.append]) == ABORTED
    assert "undeclared outcome 'surprise'" in outcome_of(events, "ROOT/LIAR").error


def test_preempt_before_start_runs_nothing() -> None:
    ran: list[str] = []
    sm = StateMachine(["done"])
    sm.add("A", recorder("A", ran))
    token = CancelToken()
    token.preempt()
    events: list[Event] = []
    assert run(sm, token=token, listeners=[events.append]) == PREEMPTED
    assert ran == [] and paths(events, "enter") == []


def test_preempt_during_a_transition_stops_before_the_next_state() -> None:
    token = CancelToken()
    ran: list[str] = []

    def first(ud: UserDataView, ctx: Context) -> str:
        token.preempt()
        return "next"

    sm = StateMachine(["done"])
    sm.add("FIRST", FunctionState(first, ["next"]), {"next": "SECOND"})
    sm.add("SECOND", recorder("SECOND", ran))
    assert run(sm, token=token) == PREEMPTED
    assert ran == []


def test_preempt_that_races_a_finishing_child_is_not_lost() -> None:
    token = CancelToken()

    def finishing(ud: UserDataView, ctx: Context) -> str:
        token.preempt()
        return "done"

    sm = StateMachine(["done"])
    sm.add("LAST", FunctionState(finishing, ["done"]))
    assert run(sm, token=token) == PREEMPTED


def test_preempt_reaches_a_state_deep_in_nested_machines_and_cancels_its_call() -> None:
    blocker = Blocker()
    inner = StateMachine(["done"])
    inner.add("NAVIGATE", blocker)
    outer = StateMachine(["done"])
    outer.add("MOVE", inner)
    assert preempt_when_started(outer, [blocker.started]) == [PREEMPTED]
    assert blocker.preempted.is_set()


def test_empty_machine_is_refused_before_running() -> None:
    with pytest.raises(EmptyContainerError, match="ROOT/EMPTY: StateMachine has no states"):
        run(StateMachine(["done"]).add("EMPTY", StateMachine(["done"])))


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda sm: sm.add("A", const("ok"), {"ok": "NOWHERE"}), "ROOT/A: transition 'ok' -> unknown target 'NOWHERE'"),
        (lambda sm: sm.add("A", const("ok")), "ROOT/A: outcome 'ok' is not mapped"),
        (lambda sm: sm.add("A", const("ok"), {"ok": "done", "typo": "done"}), "ROOT/A: transition for 'typo'"),
        (lambda sm: sm.add("A", const("done", input_keys=["pose"])), "ROOT/A: input key 'pose' is neither"),
        (lambda sm: sm.add("A", const("done", input_keys=["pose"]), remapping={"pose": "p"}), "remapped to 'p'"),
        (lambda sm: sm.add("A", const("done"), remapping={"pose": "p"}), "ROOT/A: remapping names undeclared keys"),
    ],
)
def test_wiring_errors_name_the_state(build: Callable[[StateMachine], object], message: str) -> None:
    sm = StateMachine(["done"])
    build(sm)
    with pytest.raises(ValidationError, match=message.replace("(", r"\(")):
        run(sm)


def test_missing_start_state_and_unwritten_output_are_refused() -> None:
    with pytest.raises(ValidationError, match="start state 'GO' was never added"):
        run(StateMachine(["done"], start="GO").add("A", const("done")))
    with pytest.raises(ValidationError, match="ROOT: output key 'pose' is not written by any child"):
        run(StateMachine(["done"], output_keys=["pose"]).add("A", const("done")))


def test_missing_root_input_is_refused() -> None:
    sm = StateMachine(["done"], input_keys=["object"]).add("A", const("done"))
    with pytest.raises(ValidationError, match=r"ROOT: userdata lacks input keys \['object'\]"):
        run(sm, {})


def test_duplicate_labels_and_labels_clashing_with_outcomes_are_refused() -> None:
    sm = StateMachine(["done"]).add("A", const("done"))
    with pytest.raises(ValidationError, match="used twice"):
        sm.add("A", const("done"))
    with pytest.raises(ValidationError, match="also an outcome"):
        sm.add("done", const("done"))


def test_a_cycle_runs_until_a_state_breaks_out() -> None:
    visits: list[int] = []

    def count(ud: UserDataView, ctx: Context) -> str:
        visits.append(1)
        return "again" if len(visits) < 3 else "enough"

    sm = StateMachine(["done"])
    sm.add("LOOP", FunctionState(count, ["again", "enough"]), {"again": "LOOP", "enough": "done"})
    assert run(sm) == "done" and len(visits) == 3


def test_preempt_ends_the_machine_even_when_preempted_is_mapped_back_into_a_cycle() -> None:
    blocker = Blocker()
    sm = StateMachine(["done"]).add("RETRY", blocker, {PREEMPTED: "RETRY"})
    assert preempt_when_started(sm, [blocker.started]) == [PREEMPTED]
