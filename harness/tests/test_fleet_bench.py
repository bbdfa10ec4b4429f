"""The fleet bench's pieces: a task goes to the robot with the earliest estimated finish, and a small fleet serves
its tasks in one world without robot-robot collisions."""

from __future__ import annotations

import math

import pytest

from harness.fetch_trials import scene
from harness.fleet import ENV, Run, Task, make_tasks, run_fleet
from services.sim.fleet import Fleet
from shared.environment import Scenario
from shared.geometry import Pose2D


@pytest.fixture(scope="module")
def tasks():
    return make_tasks(3, seed=1)


def test_a_task_goes_to_the_robot_that_finishes_it_first(tasks):
    task = tasks[0]
    near = Pose2D(task.trial.obj.x, task.trial.obj.y, 0.0)
    env = scene(ENV).env
    far = env.place("charging")
    fleet = Fleet(["r1", "r2"])
    try:
        starts = [Pose2D(far.x, far.y, 90.0), Pose2D(far.x, far.y, 90.0)]
        fleet.reset(Scenario("dispatch", ENV, starts[0], [t.trial.obj for t in tasks]), starts)
        r2 = fleet.bodies["r2"]
        r2.sim.world.robot.set_base(_free_near(fleet, near))
        r2.mark()
        run = Run(fleet, starts, tasks)
        assert run.dispatch(Task(0, task.arrival, task.trial)) == "r2"  # nearer the object
        assert run.dispatch(Task(1, task.arrival, task.trial)) == "r1"  # r2's queue now ends later than r1's drive
    finally:
        fleet.close()


def _free_near(fleet, pose):
    """A free floor pose within a metre of `pose` (the object stands on furniture)."""
    nav = fleet.first.nav
    for r in (0.6, 0.7, 0.8, 0.9, 1.0):
        for k in range(16):
            x, y = pose.x + r * math.cos(k * math.pi / 8), pose.y + r * math.sin(k * math.pi / 8)
            if nav.blocker(x, y) is None:
                return Pose2D(x, y, 0.0)
    raise AssertionError("no free place near the object")


def test_two_robots_in_one_world_serve_every_task_without_colliding(tasks):
    figures, tracks = run_fleet(tasks, 2, seed=1)
    assert [t.name for t in tracks] == ["r1", "r2"] and all(len(t.path) > 2 for t in tracks)
    assert figures["tasks"] == 3 and sum(figures["tasks_per_robot"].values()) == 3
    assert figures["delivered"] + len(figures["failed"]) == 3 and figures["delivered"] >= 2
    assert figures["collisions"] == 0 and figures["closest_gap_m"] > 0
    assert figures["mean_time_to_deliver_s"] > 0 and figures["tasks_per_sim_hour"] > 0
