"""Concurrence: outcome maps, sibling preemption, and the races SMACH users report."""

import threading

import pytest

from services.coordinator.statemachine import (
    ABORTED,
    PREEMPTED,
    CancelToken,
    Concurrence,
    Context,
    EmptyContainerError,
    Event,
    FunctionState,
    Sequence,
    UserDataView,
    ValidationError,
    run,
)
from services.coordinator.tests.test_statemachine_support import (
    Blocker,
    Stubborn,
    const,
    outcome_of,
    preempt_when_started,
    recorder,
    writer,
)


def test_outcome_map_combines_children_outcomes() -> None:
    cc = Concurrence(["both", "partial"], default_outcome="partial", outcome_map={"both": {"A": "ok", "B": "ok"}})
    cc.add("A", const("ok", ["ok", "bad"])).add("B", const("ok", ["ok", "bad"]))
    assert run(cc) == "both"
    cc = Concurrence(["both", "partial"], default_outcome="partial", outcome_map={"both": {"A": "ok", "B": "ok"}})
    cc.add("A", const("ok", ["ok", "bad"])).add("B", const("bad", ["ok", "bad"]))
    assert run(cc) == "partial"


def test_children_really_run_at_the_same_time() -> None:
    barrier = threading.Barrier(2, timeout=10)

    def meet(ud: UserDataView, ctx: Context) -> str:
        barrier.wait()
        return "met"

    cc = Concurrence(["done"], default_outcome="done", outcome_map={"done": {"A": "met", "B": "met"}})
    cc.add("A", FunctionState(meet, ["met"])).add("B", FunctionState(meet, ["met"]))
    assert run(cc) == "done"


def test_monitor_pattern_termination_callback_preempts_the_task() -> None:
    task = Blocker()
    cc = Concurrence(
        ["paused", "done"], default_outcome="done",
        outcome_map={"paused": {"MONITOR": "pause"}},
        child_termination_cb=lambda outcomes: "MONITOR" in outcomes,
    )
    cc.add("TASK", task).add("MONITOR", FunctionState(lambda ud, ctx: task.started.wait(10) and "pause", ["pause"]))
    events: list[Event] = []
    assert run(cc, listeners=[events.append]) == "paused"
    assert task.preempted.is_set()
    assert outcome_of(events, "ROOT/TASK").outcome == PREEMPTED


def test_preempting_a_concurrence_while_children_run_reaches_all_of_them() -> None:
    blockers = [Blocker(), Blocker(), Blocker()]
    cc = Concurrence(["done"], default_outcome="done")
    for index, blocker in enumerate(blockers):
        cc.add(f"C{index}", blocker)
    assert preempt_when_started(cc, [blocker.started for blocker in blockers]) == [PREEMPTED]
    assert all(blocker.preempted.is_set() for blocker in blockers)


def test_preempt_arriving_while_the_concurrence_terminates_still_preempts() -> None:
    token = CancelToken()

    def finish_then_preempt(ud: UserDataView, ctx: Context) -> str:
        token.preempt()
        return "ok"

    cc = Concurrence(["succeeded"], default_outcome="succeeded", outcome_map={"succeeded": {"A": "ok"}})
    cc.add("A", FunctionState(finish_then_preempt, ["ok"]))
    seq = Sequence(["succeeded"], connector_outcome="succeeded")
    seq.add("CC", cc).add("AFTER", const("succeeded"))
    events: list[Event] = []
    assert run(seq, token=token, listeners=[events.append]) == PREEMPTED
    assert outcome_of(events, "ROOT/CC").outcome == PREEMPTED
    assert not any(event.path == "ROOT/AFTER" and event.kind == "enter" for event in events)


def test_preempt_before_start_runs_no_child() -> None:
    ran: list[str] = []
    cc = Concurrence(["done"], default_outcome="done")
    cc.add("A", recorder("A", ran))
    token = CancelToken()
    token.preempt()
    assert run(cc, token=token) == PREEMPTED
    assert ran == []


def test_exception_in_a_child_aborts_the_concurrence_and_stops_the_siblings() -> None:
    sibling = Blocker()

    def explode(ud: UserDataView, ctx: Context) -> str:
        sibling.started.wait(10)
        raise ValueError("laser unplugged")

    cc = Concurrence(["done"], default_outcome="done")
    cc.add("SCAN", FunctionState(explode, ["done"])).add("MOVE", sibling)
    events: list[Event] = []
    assert run(cc, listeners=[events.append]) == ABORTED
    assert sibling.preempted.is_set()
    assert "ValueError: laser unplugged" in outcome_of(events, "ROOT/SCAN").error


def test_an_aborted_child_can_be_mapped_explicitly() -> None:
    cc = Concurrence(["degraded", "done"], default_outcome="done", outcome_map={"degraded": {"A": ABORTED}})
    cc.add("A", FunctionState(lambda ud, ctx: 1 / 0, ["done"])).add("B", const("done"))
    assert run(cc) == "degraded"


def test_failing_termination_callback_aborts_with_its_error() -> None:
    cc = Concurrence(["done"], default_outcome="done", child_termination_cb=lambda outcomes: 1 / 0)
    cc.add("A", const("done"))
    events: list[Event] = []
    assert run(cc, listeners=[events.append]) == ABORTED
    assert "ZeroDivisionError" in outcome_of(events, "ROOT").error


def test_stubborn_child_is_cut_off_by_its_timeout_while_siblings_finish() -> None:
    stubborn = Stubborn(timeout=0.1)
    cc = Concurrence(["done", "late"], default_outcome="done", outcome_map={"late": {"SLOW": "timeout"}})
    cc.add("SLOW", stubborn).add("FAST", const("done"))
    try:
        assert run(cc) == "late"
    finally:
        stubborn.release.set()


def test_children_share_the_concurrence_userdata() -> None:
    cc = Concurrence(["done"], default_outcome="done", output_keys=["a", "b"])
    cc.add("A", writer("a", "A")).add("B", writer("b", "B"))
    userdata: dict[str, str] = {}
    assert run(cc, userdata) == "done"
    assert userdata == {"a": "A", "b": "B"}


def test_empty_concurrence_is_refused() -> None:
    with pytest.raises(EmptyContainerError, match="ROOT: Concurrence has no children"):
        run(Concurrence(["done"], default_outcome="done"))


@pytest.mark.parametrize(
    ("default", "outcome_map", "message"),
    [
        ("nope", {}, "default outcome 'nope'"),
        ("done", {"other": {"A": "done"}}, "unknown outcome 'other'"),
        ("done", {"done": {"Z": "done"}}, "unknown child 'Z'"),
        ("done", {"done": {"A": "weird"}}, "ROOT/A: outcome map expects unknown outcome 'weird'"),
    ],
)
def test_outcome_map_wiring_errors(default: str, outcome_map: dict, message: str) -> None:
    cc = Concurrence(["done"], default_outcome=default, outcome_map=outcome_map).add("A", const("done"))
    with pytest.raises(ValidationError, match=message):
        run(cc)
