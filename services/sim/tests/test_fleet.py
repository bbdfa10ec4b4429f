"""Several robots in one world: their bodies share the PyBullet world and the truth, their tracks are moving
obstacles to each other's moves, and a robot standing in the way is driven round."""

from __future__ import annotations

import math

import pytest

from services.sim.fleet import CHECK_STEP_S, CLEARANCE, Fleet, Track, closest_approaches
from services.sim.robot import BASE_RADIUS
from shared.environment import GraspableObject, Scenario
from shared.geometry import Pose2D
from shared.messages import sim as m

MILK = GraspableObject("MilkBox0", "MilkBox", "KitchenTable1", 2.0, 5.35, 0.07, 0.07, 0.2)
START = Pose2D(4.8, 4.7, 90.0)


@pytest.fixture
def fleet():
    f = Fleet(["r1", "r2"])
    f.reset(Scenario("two", "salford-house", START, [MILK]), [START, Pose2D(4.8, 5.7, 90.0)])
    yield f
    f.close()


def moments(fleet, name, req):
    sim = fleet.bodies[name].sim
    start = sim.world.robot.base_pose()
    path, goal = sim._path(req, start)
    turn = goal.yaw - start.yaw
    duration = sim.time.travel(path.length, turn, True)
    n = math.ceil(duration / CHECK_STEP_S)
    return [(sim.sim_time + k * CHECK_STEP_S, path.prefix(sim.time.progress(k * CHECK_STEP_S, path.length, turn)).points[-1]) for k in range(n + 1)]


def test_robots_share_one_world_and_its_truth(fleet):
    r1, r2 = fleet.bodies["r1"].sim, fleet.bodies["r2"].sim
    assert r1.world.client == r2.world.client and r1.world.robot.body != r2.world.robot.body
    assert r2.world.objects is r1.world.objects and r2.truth is r1.truth
    assert {"robot", "robot r2"} <= set(r1.world.names.values())
    assert r2.state().pose.y == pytest.approx(5.7) and r1.state().pose.y == pytest.approx(4.7)
    r2.wait(30.0)
    assert r2.sim_time == 30.0 and r1.sim_time == 0.0  # each robot its own clock


def test_a_track_stands_before_and_after_what_was_simulated():
    t = Track(((0.0, 0.0), (1.0, 0.0)), 1.0, 10.0, BASE_RADIUS, name="r1", times=(10.0, 12.0))
    assert t.position(0.0) == (0.0, 0.0) and t.position(11.0) == (0.5, 0.0) and t.position(99.0) == (1.0, 0.0)
    assert t.end_time == 12.0


def test_a_move_through_a_standing_robot_conflicts_and_is_driven_round(fleet):
    to = m.NavigateRequest(pose=Pose2D(4.8, 6.8, 90.0))  # straight through r2 at (4.8, 5.7)
    hit = fleet.conflict("r1", moments(fleet, "r1", to))
    assert hit is not None and hit[1] == "r2"
    sim = fleet.bodies["r1"].sim
    plain = sim.nav
    sim.nav = fleet.around(fleet.standing("r1", 0.0, 60.0))
    assert sim.nav.state.shape == plain.state.shape
    way = moments(fleet, "r1", to)
    assert fleet.conflict("r1", way) is None
    sim.navigate(to)
    sim.nav = plain
    assert min(math.dist(xy, (4.8, 5.7)) for _, xy in way) - 2 * BASE_RADIUS >= CLEARANCE - 0.02


def test_a_robot_that_drove_past_is_a_moving_obstacle_at_the_right_times(fleet):
    r1 = fleet.bodies["r1"]
    r1.sim.watch = lambda t, arm: r1.mark_at(t)
    r1.sim.navigate(m.NavigateRequest(pose=Pose2D(5.8, 4.7, 90.0)))
    r1.sim.watch = None
    r1.mark()
    track = fleet.others("r2")[0]
    assert track.position(0.0) == pytest.approx((4.8, 4.7), abs=1e-6)
    assert track.position(r1.sim.sim_time + 100)[0] == pytest.approx(5.8, abs=0.05)
    tm = r1.sim.time
    halfway = track.position(tm.startup_s + 0.5 / tm.speed)[0]  # half of the metre driven (an exact pose then aligns)
    assert halfway == pytest.approx(5.3, abs=0.06)  # the drive was recorded as it went, not as a jump
    pairs = closest_approaches([track, fleet.others("r1")[0]], 0.0, r1.sim.sim_time)
    assert pairs[0][4] == 0 and pairs[0][2] == pytest.approx(1.0 - 2 * BASE_RADIUS, abs=0.02)
