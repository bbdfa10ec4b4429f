"""The coordinator against the real services over Zenoh: the fetch flow of Fig. 4.9/6.1, replanning when the
object is not where the KB thinks, re-grounding when the first region does not reach it, and the monitoring
layer (cancel mid-move, pause and resume, pre-emption by priority, the queue)."""

from __future__ import annotations

import math
import time

import msgspec
import pytest

from services.coordinator.tests.conftest import SimFaults, System
from shared.environment import GraspableObject, Scenario, load_scenario
from shared.geometry import Pose2D
from shared.messages import kb, sim
from shared.messages.coordinator import (
    QueueReply,
    QueueRequest,
    StartReply,
    StartRequest,
    TaskRequest,
    TaskStatus,
)
from shared.rpc import RemoteError

MILK = {"name": "MilkBox0", "cls": "MilkBox", "l": 0.07, "w": 0.07, "h": 0.2}
ON_DISHWASHER = GraspableObject(parent="Dishwasher0", x=-2.95, y=0.2, **MILK)
ON_TABLE = GraspableObject(parent="Table0", x=0.65, y=0.79, **MILK)


def start(system: System, req: StartRequest) -> str:
    return system.client.call("coordinator", "start", req, StartReply).task_id


def control(system: System, method: str, task_id: str, timeout: float = 5.0) -> TaskStatus:
    return system.client.call("coordinator", method, TaskRequest(task_id), TaskStatus, timeout)


def finished(system: System, task_id: str) -> TaskStatus:
    """The task's status once its final event has arrived."""
    system.events.wait_for(lambda e: e.task_id == task_id and e.result is not None, timeout=60.0)
    return control(system, "status", task_id)


def calls(status: TaskStatus) -> list[str]:
    return [s.call for s in status.steps]


def test_happy_path_runs_the_thesis_flow_and_reports_it(system: System) -> None:
    task = start(system, StartRequest("MilkBox0", scenario="exp1"))
    status = finished(system, task)
    r = status.result
    assert r is not None and r.outcome == "succeeded", r
    flow = [c for c in calls(status) if c not in ("sim.localise", "kb.update", "kb.places")]
    assert flow == ["sim.reset", "kb.reset", "planner.plan", "grounding-scan.ground", "sim.navigate", "sim.detect",
                    "sim.sense_human", "grounding-grasp.ground", "sim.navigate", "sim.detect", "grounding-grasp.reach", "sim.grasp",
                    "sim.put_on_tray", "sim.navigate", "sim.deliver"]
    assert r.workspaces == ["Dishwasher0"] and r.found_from is not None
    assert (r.found_from.x, r.found_from.y, r.found_from.yaw) == pytest.approx((-2.3, 0.159, 0.0))
    (grounding,) = r.groundings
    assert grounding.c == pytest.approx(1.0) and pytest.approx(0.71, abs=0.01) == grounding.RL
    assert r.grasped_from is not None and r.detected is not None
    d = math.dist((r.grasped_from.x, r.grasped_from.y), (r.detected.x, r.detected.y))
    assert grounding.band[0] - 0.03 < d < grounding.band[1] + 0.03
    assert r.regroundings == 0 and r.reach_checks[0].grasp_here and r.grasp_attempts == 1 and r.grasp_type
    assert 0 < r.reach_time_s < 30.0
    assert r.steps == len(status.steps) and r.sim_time_s == pytest.approx(sum(s.duration_s for s in status.steps))
    state = system.client.call("sim", "state", sim.StateRequest(), sim.SimState)
    assert state.holding is None and state.tray == [] and state.sim_time == pytest.approx(r.sim_time_s)
    assert system.client.call("kb", "location_of", kb.LocationRequest("MilkBox0"), kb.ObjectInfo).status == "delivered"
    events = system.events.of(task)
    assert [e.seq for e in events] == list(range(1, len(events) + 1))
    assert [e.step for e in events if e.kind == "step"] == status.steps
    assert events[-1].kind == "task" and events[-1].state == "succeeded"


def test_object_not_where_the_kb_thinks_is_replanned_until_found(system: System) -> None:
    truth_elsewhere = Scenario(name="milk-moved", env="ipa-kitchen", robot=Pose2D(0.0, 0.0), truth=[ON_DISHWASHER],
                               belief=[ON_TABLE])
    status = finished(system, start(system, StartRequest("MilkBox0", inline=truth_elsewhere)))
    r = status.result
    assert r is not None and r.outcome == "succeeded", r
    assert r.workspaces[0] == "Table0" and r.workspaces[-1] == "Dishwasher0"
    assert r.replans == len(r.workspaces) - 1 >= 1
    assert calls(status).count("planner.plan") == r.replans + 1
    told = [s.detail for s in status.steps if s.call == "kb.update"]
    assert "tell the KB not_found(MilkBox0, Table0)" in told


def test_first_region_out_of_reach_after_detection_is_grounded_again(system: System) -> None:
    """The KB holds a stale detection 20 cm off the truth: the plan skips the search, the region grounded from it
    does not reach the object seen from there (heading error > 10 deg), so the coordinator grounds again."""
    c = system.client
    c.call("sim", "reset", sim.ResetRequest("exp1"), sim.ResetReply)
    c.call("kb", "reset", kb.Reset("ipa-kitchen", [ON_DISHWASHER]), kb.ResetReply)
    c.call("kb", "update", kb.UpdateRequest(kb.Detected("MilkBox0", "Dishwasher0", -2.95, 0.40, 0.95)), kb.UpdateReply)
    status = finished(system, start(system, StartRequest("MilkBox0", reset=False)))
    r = status.result
    assert r is not None and r.outcome == "succeeded", r
    assert "grounding-scan.ground" not in calls(status)
    assert r.regroundings == 1 and len(r.groundings) == 2
    assert [check.grasp_here for check in r.reach_checks] == [False, True]
    assert r.groundings[0].object.y == pytest.approx(0.40)
    assert r.groundings[1].object.y == pytest.approx(0.2, abs=0.01)


def test_out_of_regroundings_the_grasp_is_tried_where_the_base_stands(system: System) -> None:
    """As `srs bench fetch` does: the reach re-check below its threshold with no re-grounding left sends the base to
    grasp from where it stands, not to fail "out of reach" (the ring is conservative; the grasp checks its motion)."""
    c = system.client
    c.call("sim", "reset", sim.ResetRequest("exp1"), sim.ResetReply)
    c.call("kb", "reset", kb.Reset("ipa-kitchen", [ON_DISHWASHER]), kb.ResetReply)
    c.call("kb", "update", kb.UpdateRequest(kb.Detected("MilkBox0", "Dishwasher0", -2.95, 0.40, 0.95)), kb.UpdateReply)
    status = finished(system, start(system, StartRequest("MilkBox0", reset=False, max_regroundings=0)))
    r = status.result
    assert r is not None and [check.grasp_here for check in r.reach_checks] == [False], r.reach_checks
    assert r.regroundings == 0 and len(r.groundings) == 1 and r.grasp_attempts >= 1, r
    flow = calls(status)
    assert flow[flow.index("grounding-grasp.reach") + 1] == "sim.grasp", flow
    assert "out of reach (R =" not in r.reason


def test_failed_grasp_is_grounded_again_and_retried(system: System, faults: SimFaults) -> None:
    faults.failing_grasps = 1
    status = finished(system, start(system, StartRequest("MilkBox0", scenario="exp1")))
    r = status.result
    assert r is not None and r.outcome == "succeeded", r
    assert r.grasp_attempts == 2 and len(r.groundings) == 2 and r.regroundings == 0
    assert [s.ok for s in status.steps if s.call == "sim.grasp"] == [False, True]


def test_grasp_attempt_limit_fails_with_the_last_reason(system: System, faults: SimFaults) -> None:
    faults.failing_grasps = 5
    r = finished(system, start(system, StartRequest("MilkBox0", scenario="exp1", max_grasp_attempts=2))).result
    assert r is not None and r.outcome == "failed"
    assert r.grasp_attempts == 2 and "after 2 attempts" in r.reason and "injected grasp failure" in r.reason
    assert faults.failing_grasps == 3


def test_exact_pose_takes_longer_to_reach_than_the_region(system: System) -> None:
    region = finished(system, start(system, StartRequest("MilkBox0", scenario="exp1"))).result
    exact = finished(system, start(system, StartRequest("MilkBox0", scenario="exp1", approach="pose"))).result
    assert region is not None and exact is not None and exact.outcome == region.outcome == "succeeded"
    assert exact.reach_time_s > region.reach_time_s + 10.0


def moving_pose(system: System, task_id: str, origin: Pose2D, at_least: float = 0.1) -> Pose2D:
    """The base's true pose once the task's first move has taken it `at_least` metres from `origin`."""
    deadline = time.monotonic() + 30.0
    while not control(system, "status", task_id).active.endswith("/MOVE"):
        assert time.monotonic() < deadline, "the task never reached its first move"
        time.sleep(0.02)
    while True:
        pose = system.client.call("sim", "state", sim.StateRequest(), sim.SimState).pose
        if math.dist((pose.x, pose.y), (origin.x, origin.y)) >= at_least:
            return pose
        assert time.monotonic() < deadline, "the base never moved"
        time.sleep(0.02)


def test_cancel_mid_move_preempts_within_a_second_and_the_sim_stops(paced: System) -> None:
    origin = load_scenario("exp1").robot
    task = start(paced, StartRequest("MilkBox0", scenario="exp1"))
    moving_pose(paced, task, origin)
    stops = paced.faults.sim_calls.count("stop")
    t0 = time.monotonic()
    status = control(paced, "cancel", task)
    assert time.monotonic() - t0 < 1.0
    assert status.state == "preempted" and status.result is not None
    assert status.result.outcome == "preempted" and status.result.reason == "cancelled"
    assert paced.faults.sim_calls.count("stop") == stops + 1 and calls(status)[-1] == "sim.stop"
    here = paced.client.call("sim", "state", sim.StateRequest(), sim.SimState).pose
    goal = status.result.scan_poses[0]
    assert math.dist((here.x, here.y), (origin.x, origin.y)) >= 0.1
    assert math.dist((here.x, here.y), (goal.x, goal.y)) > 0.1
    assert math.dist((origin.x, origin.y), (here.x, here.y)) + math.dist((here.x, here.y), (goal.x, goal.y)) \
        < math.dist((origin.x, origin.y), (goal.x, goal.y)) + 0.1  # on the way there
    time.sleep(0.5)
    assert paced.client.call("sim", "state", sim.StateRequest(), sim.SimState).pose == here
    assert len(control(paced, "status", task).steps) == len(status.steps)
    assert paced.client.call("kb", "location_of", kb.LocationRequest("MilkBox0"), kb.ObjectInfo).status == "on_workspace"


def test_a_move_stopped_by_someone_else_is_a_failed_move(paced: System) -> None:
    task = start(paced, StartRequest("MilkBox0", scenario="exp1"))
    moving_pose(paced, task, load_scenario("exp1").robot)
    assert paced.client.call("sim", "stop", sim.StopRequest(), sim.StopReply).stopped
    moved = paced.events.wait_for(lambda e: e.task_id == task and e.kind == "outcome" and e.path.endswith("/MOVE"), 10.0)
    assert moved.outcome == "failed"
    assert control(paced, "cancel", task).result is not None


def test_pause_holds_the_task_between_calls_and_resume_finishes_it(paced: System) -> None:
    task = start(paced, StartRequest("MilkBox0", scenario="exp2"))
    moving_pose(paced, task, load_scenario("exp2").robot)
    assert control(paced, "pause", task).state == "paused"
    moved = paced.events.wait_for(lambda e: e.task_id == task and e.kind == "step" and e.step is not None
                                  and e.step.call == "sim.navigate")
    assert moved.step is not None and moved.step.ok  # the move under way ran to its end
    steps, sim_calls = len(control(paced, "status", task).steps), len(paced.faults.sim_calls)
    time.sleep(0.5)
    paused = control(paced, "status", task)
    assert paused.state == "paused" and len(paused.steps) == steps and len(paced.faults.sim_calls) == sim_calls
    assert control(paced, "resume", task).state == "running"
    r = finished(paced, task).result
    assert r is not None and r.outcome == "succeeded" and r.workspaces == ["Table0"]


def test_higher_priority_start_preempts_and_lower_or_equal_is_queued_by_priority(paced: System) -> None:
    first = start(paced, StartRequest("MilkBox0", scenario="exp1", priority=1))
    moving_pose(paced, first, load_scenario("exp1").robot)
    low = paced.client.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2", priority=0), StartReply)
    equal = paced.client.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2", priority=1), StartReply)
    assert (low.queue_position, equal.queue_position) == (1, 1)  # the equal one goes ahead of the lower
    assert control(paced, "status", low.task_id).state == "queued" and control(paced, "status", low.task_id).queue_position == 2
    assert queue(paced) == [(first, "running"), (equal.task_id, "queued"), (low.task_id, "queued")]
    with pytest.raises(RemoteError) as nothing_to_pause:
        control(paced, "pause", low.task_id)
    assert nothing_to_pause.value.code == "bad_request" and "queued (position 2)" in nothing_to_pause.value.message
    assert control(paced, "status", first).state == "running"
    stops = paced.faults.sim_calls.count("stop")
    t0 = time.monotonic()
    reply = paced.client.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2", priority=2), StartReply)
    assert time.monotonic() - t0 < 1.0 and reply.preempted == first and reply.queue_position == 0
    old = control(paced, "status", first).result
    assert old is not None and old.outcome == "preempted" and reply.task_id in old.reason
    assert paced.faults.sim_calls.count("stop") == stops + 1
    moving_pose(paced, reply.task_id, load_scenario("exp2").robot)  # the robot drives for the new task
    assert queue(paced) == [(reply.task_id, "running"), (equal.task_id, "queued"), (low.task_id, "queued")]
    withdrawn = control(paced, "cancel", low.task_id)
    assert withdrawn.state == "preempted" and withdrawn.result is not None and withdrawn.result.reason == "cancelled while queued"
    assert control(paced, "cancel", reply.task_id).state == "preempted"
    paced.events.wait_for(lambda e: e.task_id == equal.task_id and e.kind == "task" and e.state == "running", 10.0)
    assert queue(paced) == [(equal.task_id, "running")]  # the queue's next started once the robot was free
    assert control(paced, "cancel", equal.task_id).state == "preempted"
    assert queue(paced) == []


def queue(system: System) -> list[tuple[str, str]]:
    """The coordinator's queue as (task id, state), the running task first."""
    return [(t.task_id, t.state) for t in system.client.call("coordinator", "queue", QueueRequest(), QueueReply).tasks]


def test_bad_start_requests_are_refused(system: System) -> None:
    with pytest.raises(RemoteError) as nothing:
        start(system, StartRequest("MilkBox0"))
    assert nothing.value.code == "bad_request"
    with pytest.raises(RemoteError) as mismatch:
        start(system, StartRequest("MilkBox0", env="milan-home", scenario="exp1"))
    assert mismatch.value.code == "bad_request" and "ipa-kitchen" in mismatch.value.message
    with pytest.raises(RemoteError) as unknown:
        control(system, "status", "no-such-task")
    assert unknown.value.code == "not_found"


@pytest.mark.parametrize("bad", [
    {"obj": "Unicorn0"}, {"profile": "no-such-robot"}, {"e_nav": -0.1}, {"max_grasp_attempts": -5}, {"e_nav": 1e308},
])
def test_a_bad_start_is_refused_before_the_sim_or_the_kb_is_touched(system: System, bad: dict) -> None:
    before = list(system.faults.sim_calls)
    req = msgspec.structs.replace(StartRequest("MilkBox0", scenario="exp2"), **bad)
    with pytest.raises(RemoteError) as refused:
        system.client.call_raw("coordinator", "start", msgspec.json.encode(req), StartReply)
    assert refused.value.code == "bad_request"
    assert system.faults.sim_calls == before
