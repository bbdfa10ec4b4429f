"""Introspection events and the Graphviz dot rendering."""

import re

from services.coordinator.statemachine import (
    TIMEOUT,
    Concurrence,
    Context,
    Event,
    FunctionState,
    Iterator,
    Sequence,
    StateMachine,
    UserDataView,
    run,
    to_dot,
)
from services.coordinator.tests.test_statemachine_support import const, writer


def test_events_pair_enter_and_outcome_with_userdata_keys() -> None:
    sm = StateMachine(["done"], input_keys=["object"], output_keys=["pose"])
    sm.add("DETECT", writer("pose", 1, input_keys=["object"]))
    events: list[Event] = []
    run(sm, {"object": "MilkBox0"}, listeners=[events.append], label="FETCH")
    assert [(e.kind, e.path, e.outcome, e.userdata_keys) for e in events] == [
        ("enter", "FETCH", None, ("object",)),
        ("enter", "FETCH/DETECT", None, ("object",)),
        ("outcome", "FETCH/DETECT", "done", ("object", "pose")),
        ("outcome", "FETCH", "done", ("object", "pose")),
    ]
    assert all(later.t >= earlier.t for earlier, later in zip(events, events[1:]))
    assert set(events[0].as_dict()) == {"kind", "path", "t", "userdata_keys", "outcome", "error"}


def test_a_failing_listener_does_not_disturb_execution_or_other_listeners() -> None:
    def broken(event: Event) -> None:
        raise RuntimeError("publisher down")

    events: list[Event] = []
    assert run(StateMachine(["done"]).add("A", const("done")), listeners=[broken, events.append]) == "done"
    assert len(events) == 4


def _fetch_machine() -> StateMachine:
    """A machine with every container kind nested inside it."""

    def scan(ud: UserDataView, ctx: Context) -> str:
        return "found"

    body = FunctionState(scan, ["found", "not_found"], ["pose"])
    search = Iterator(["found", "exhausted"], "poses", "pose", body, continue_outcomes=["not_found"])
    monitored = Concurrence(
        ["done", "paused", "stuck"], default_outcome="done",
        outcome_map={"paused": {"MONITOR": "pause"}, "stuck": {"NAVIGATE": TIMEOUT}},
    )
    navigate = StateMachine(["arrived"]).add("GO", const("arrived"))
    monitored.add("MONITOR", const("pause", ["pause", "quiet"])).add("NAVIGATE", navigate)
    pick = Sequence(["succeeded", "failed"], connector_outcome="succeeded")
    pick.add("GRASP", const("succeeded", ["succeeded", "failed"])).add("TRAY", const("succeeded"))
    sm = StateMachine(["done", "failed"], input_keys=["poses"])
    sm.add("SEARCH", search, {"found": "MOVE", "exhausted": "failed"})
    sm.add("MOVE", monitored, {"done": "PICK", "paused": "failed", "stuck": "failed"})
    sm.add("PICK", pick, {"succeeded": "done"})
    return sm


def test_dot_draws_nested_containers_as_clusters_with_outcome_edges() -> None:
    dot = to_dot(_fetch_machine(), label="FETCH")
    clusters = re.findall(r'subgraph "cluster_([^"]+)"', dot)
    assert clusters == ["FETCH", "FETCH/SEARCH", "FETCH/MOVE", "FETCH/MOVE/NAVIGATE", "FETCH/PICK"]
    assert '"FETCH/MOVE/NAVIGATE:timeout" -> "FETCH/MOVE:stuck" [label="timeout", style=dashed]' in dot
    assert '"FETCH:start" -> "FETCH/SEARCH:next"' in dot
    assert '"FETCH/SEARCH:found" -> "FETCH/MOVE/MONITOR" [label="found"]' in dot
    assert '"FETCH/SEARCH/BODY" -> "FETCH/SEARCH:next" [label="not_found"]' in dot
    assert '"FETCH/MOVE/MONITOR" -> "FETCH/MOVE:paused" [label="pause", style=dashed]' in dot
    assert '"FETCH/PICK/GRASP" -> "FETCH/PICK/TRAY" [label="succeeded"]' in dot
    assert '"FETCH/PICK:succeeded" -> "FETCH:done" [label="succeeded"]' in dot
    assert dot.count("{") == dot.count("}")


def test_dot_gives_every_edge_end_a_declared_node() -> None:
    dot = to_dot(_fetch_machine())
    declared = set(re.findall(r'^\s*("[^"]+") \[', dot, re.MULTILINE))
    ends = re.findall(r'("[^"]+") -> ("[^"]+")', dot)
    assert ends
    assert {node for edge in ends for node in edge} <= declared


def test_dot_of_a_leaf_is_a_single_node() -> None:
    assert to_dot(const("done"), label="ALONE").count('"ALONE" [label="ALONE"]') == 1
