"""Sequence and Iterator containers."""

import pytest

from services.coordinator.statemachine import (
    PREEMPTED,
    Context,
    EmptyContainerError,
    Event,
    FunctionState,
    Iterator,
    Sequence,
    StateMachine,
    UserDataView,
    ValidationError,
    run,
)
from services.coordinator.tests.test_statemachine_support import Blocker, const, paths, preempt_when_started


def test_sequence_runs_states_in_order_on_the_connector() -> None:
    seq = Sequence(["succeeded", "failed"], connector_outcome="succeeded")
    seq.add("MOVE", const("succeeded", ["succeeded", "failed"]))
    seq.add("GRASP", const("succeeded", ["succeeded", "failed"]))
    seq.add("TRAY", const("succeeded", ["succeeded", "failed"]))
    events: list[Event] = []
    assert run(seq, listeners=[events.append]) == "succeeded"
    assert paths(events, "enter") == ["ROOT", "ROOT/MOVE", "ROOT/GRASP", "ROOT/TRAY"]


def test_sequence_leaves_early_on_another_outcome() -> None:
    seq = Sequence(["succeeded", "failed"], connector_outcome="succeeded")
    seq.add("MOVE", const("failed", ["succeeded", "failed"]))
    seq.add("GRASP", const("succeeded"))
    events: list[Event] = []
    assert run(seq, listeners=[events.append]) == "failed"
    assert "ROOT/GRASP" not in paths(events, "enter")


def test_sequence_keeps_an_explicit_connector_transition() -> None:
    seq = Sequence(["succeeded", "skipped"], connector_outcome="succeeded")
    seq.add("A", const("succeeded"), {"succeeded": "skipped"})
    seq.add("B", const("succeeded"))
    assert run(seq) == "skipped"


def test_empty_sequence_is_refused() -> None:
    with pytest.raises(EmptyContainerError, match="ROOT: Sequence has no states"):
        run(Sequence(["succeeded"], connector_outcome="succeeded"))


def _scan_body(found_at: str, seen: list[str]) -> FunctionState:
    """A body that records the pose it scans from and finds the object at `found_at`."""

    def scan(ud: UserDataView, ctx: Context) -> str:
        seen.append(ud["pose"])
        if ud["pose"] == found_at:
            ud["object_pose"] = ud["pose"]
            return "found"
        return "not_found"

    return FunctionState(scan, ["found", "not_found"], ["pose"], ["object_pose"])


def test_iterator_stops_at_the_first_break_outcome_and_exports_results() -> None:
    seen: list[str] = []
    it = Iterator(
        ["found", "exhausted"], items_key="scan_poses", item_key="pose", body=_scan_body("p2", seen),
        continue_outcomes=["not_found"], output_keys=["object_pose"],
    )
    userdata = {"scan_poses": ["p1", "p2", "p3"]}
    assert run(it, userdata) == "found"
    assert seen == ["p1", "p2"]
    assert userdata["object_pose"] == "p2"


def test_iterator_is_exhausted_after_every_item_or_at_once_on_no_items() -> None:
    seen: list[str] = []
    body = _scan_body("nowhere", seen)
    it = Iterator(["found", "exhausted"], "scan_poses", "pose", body, continue_outcomes=["not_found"])
    assert run(it, {"scan_poses": ["p1", "p2"]}) == "exhausted"
    assert seen == ["p1", "p2"]
    assert run(it, {"scan_poses": []}) == "exhausted"


def test_iterator_body_remapping_and_nesting_in_a_machine() -> None:
    seen: list[str] = []
    it = Iterator(
        ["found", "exhausted"], "poses", "current", _scan_body("b", seen),
        continue_outcomes=["not_found"], output_keys=["where"], remapping={"pose": "current", "object_pose": "where"},
    )
    sm = StateMachine(["done", "give_up"], input_keys=["poses"], output_keys=["where"])
    sm.add("SEARCH", it, {"found": "done", "exhausted": "give_up"})
    userdata = {"poses": ["a", "b"]}
    assert run(sm, userdata) == "done"
    assert userdata["where"] == "b"


def test_preempting_an_iterator_stops_the_loop() -> None:
    blocker = Blocker()
    it = Iterator(["exhausted"], "items", "item", blocker, continue_outcomes=["done"])
    assert preempt_when_started(it, [blocker.started], userdata={"items": [1, 2, 3]}) == [PREEMPTED]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"exhausted_outcome": "done"}, "exhausted outcome 'done' is not an outcome"),
        ({"continue_outcomes": ["nope"]}, r"ROOT/BODY: continue outcomes \['nope'\]"),
        ({"continue_outcomes": []}, "ROOT/BODY: outcome 'not_found' neither continues"),
    ],
)
def test_iterator_wiring_errors(kwargs: dict, message: str) -> None:
    arguments = {"continue_outcomes": ["not_found"], **kwargs}
    it = Iterator(["found", "exhausted"], "poses", "pose", _scan_body("x", []), **arguments)
    with pytest.raises(ValidationError, match=message):
        run(it, {"poses": []})
