"""Several robots in one world: their bodies share the PyBullet world and the truth, their tracks are moving
obstacles to each other's moves, and a robot standing in the way is driven round."""

from __future__ import annotations

import math

import pytest

from services.sim.fleet import CHECK_STEP_S, CLEARANCE, NEAR_MISS, START_GAP, START_WITHIN, Fleet, Track, closest_approaches
from services.sim.robot import BASE_RADIUS
from shared.environment import GraspableObject, Scenario
from shared.geometry import Point2, Pose2D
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
    return fleet.bodies[name].sim.planned(req, CHECK_STEP_S)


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


# ---- a live shared world: the robots' calls come as their coordinators make them -----------------------------

SALFORD = Scenario("salford", "salford-house", START, [MILK])


@pytest.fixture
def live():
    f = Fleet(["r1", "r2"], pace=0.0)
    for name in f.bodies:
        f.live(name)
    f.reset_one("r1", m.ResetRequest(inline=SALFORD))
    yield f
    f.close()


def test_a_live_world_starts_every_robot_near_the_start_apart(live):
    poses = live.poses()
    assert (poses["r1"].x, poses["r1"].y) == pytest.approx((START.x, START.y)) and set(poses) == {"r1", "r2"}
    assert math.dist((poses["r1"].x, poses["r1"].y), (poses["r2"].x, poses["r2"].y)) - 2 * BASE_RADIUS >= START_GAP
    assert live.bodies["r2"].sim.state().scenario == "salford"


def test_a_live_robot_drives_round_another_standing_in_its_way(live):
    r2 = live.poses()["r2"]
    r1 = live.bodies["r1"].sim
    beyond = Pose2D(2 * r2.x - START.x, 2 * r2.y - START.y, 0.0)  # the far side of r2, seen from r1
    reply = r1.navigate(m.NavigateRequest(pose=beyond))
    assert reply.outcome == "arrived" and math.dist((reply.pose.x, reply.pose.y), (beyond.x, beyond.y)) < 1e-6
    assert NEAR_MISS <= live.closest < START_GAP + 0.5  # it came by r2, never near it
    assert live.poses()["r2"] == r2  # standing still all along


def test_a_live_robots_first_way_goes_round_the_footprint_of_one_standing_still(live):
    from services.sim.crowd import CLEARANCE as WALKER_CLEARANCE

    r2 = live.poses()["r2"]
    r1 = live.bodies["r1"].sim
    beyond = m.NavigateRequest(pose=Pose2D(2 * r2.x - START.x, 2 * r2.y - START.y, 0.0))
    plain, _ = r1.route(beyond, START)
    path, _, wait = r1.way_among(beyond, START)
    assert wait == 0.0  # nobody under way to let by
    near = [min(math.dist(xy, (r2.x, r2.y)) for xy in p.samples(0.02)) for p in (plain, path)]
    assert near[0] < 2 * BASE_RADIUS + WALKER_CLEARANCE - 0.1  # on the map alone the way runs by r2's body
    assert near[1] >= 2 * BASE_RADIUS + WALKER_CLEARANCE - 0.02, near  # the first way keeps the drive's clearance


def test_two_paced_robots_crossing_at_once_never_come_near():
    import threading

    fleet = Fleet(["r1", "r2"], pace=40.0)
    try:
        for name in fleet.bodies:
            fleet.live(name)
        fleet.reset_one("r1", m.ResetRequest(inline=SALFORD))
        starts = {"r2": Pose2D(5.0, 6.75, -90.0), "r1": Pose2D(3.25, 5.25, 0.0)}  # the hall; their ways cross at (5, 5.25)
        for name, pose in starts.items():
            assert fleet.bodies[name].sim.navigate(m.NavigateRequest(pose=pose)).outcome == "arrived"
        swap = {"r1": Pose2D(6.0, 5.25, 0.0), "r2": Pose2D(5.0, 4.5, -90.0)}
        replies = {}

        def go(name):
            replies[name] = fleet.bodies[name].sim.navigate(m.NavigateRequest(pose=swap[name]))

        threads = [threading.Thread(target=go, args=(n,)) for n in swap]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        assert set(replies) == {"r1", "r2"}
        assert fleet.closest >= NEAR_MISS, fleet.closest
        assert all(r.outcome == "arrived" for r in replies.values()), replies  # each yields to the other, or makes way
    finally:
        fleet.close()


def test_two_paced_robots_head_on_through_a_door_too_narrow_to_pass_take_turns():
    """The study door of salford-house (1.2 m between the walls at x = 6) lets one base through at a time: r1's drive,
    committed first, keeps the right of way, r2 gets off it and goes once r1 is through; both arrive."""
    import threading
    import time

    fleet = Fleet(["r1", "r2"], pace=10.0)
    try:
        starts = [Pose2D(7.5, 2.0, 180.0), Pose2D(4.8, 2.0, 0.0)]  # the study and the hall, either side of the door
        fleet.reset(Scenario("door", "salford-house", starts[0], []), starts)
        for name in fleet.bodies:
            fleet.live(name)
        goals = {"r1": Pose2D(4.8, 1.0, 180.0), "r2": Pose2D(7.5, 2.6, 0.0)}
        replies = {}

        def go(name, delay):
            time.sleep(delay)
            replies[name] = fleet.bodies[name].sim.navigate(m.NavigateRequest(pose=goals[name]))

        threads = [threading.Thread(target=go, args=("r1", 0.0)), threading.Thread(target=go, args=("r2", 0.5))]  # r1 first
        for t in threads:
            t.start()
        for t in threads:
            t.join(300)
        assert {n: r.outcome for n, r in replies.items()} == {"r1": "arrived", "r2": "arrived"}, replies
        assert fleet.closest >= NEAR_MISS, fleet.closest
        assert replies["r2"].closest_robot >= NEAR_MISS and replies["r2"].closest_person is None  # r1 is no person
        alone = fleet.first.nav.to_pose((starts[1].x, starts[1].y), (goals["r2"].x, goals["r2"].y)).length
        assert replies["r2"].length > alone + 0.2, (replies["r2"].length, alone)  # r2 got off r1's way first
    finally:
        fleet.close()


def test_people_are_the_worlds_whichever_robot_started_them(live):
    r1, r2 = live.bodies["r1"].sim, live.bodies["r2"].sim
    r1.wait(30.0)  # r2, idle meanwhile, joins the world's one clock at its next call
    assert r2.navigate(m.NavigateRequest(pose=Pose2D(3.25, 5.25, 0.0))).closest_person is None  # r1 is no person
    r1.walk_human(m.HumanWalkRequest([Point2(4.6, 5.75), Point2(4.6, 4.75)], 0.3))  # across r2's way, at the world's now
    assert [p.name for p in r2.sense_human().people] == ["person"] and r2.state().human is not None
    r1.wait(2.0)  # the person walks on by r1's clock; r2, idle, sees them there too: one clock
    seen = r1.state().human, r2.state().human
    assert seen[0][1] < 5.75 - 0.2 and seen[1] == pytest.approx(seen[0]), seen
    reply = r2.navigate(m.NavigateRequest(pose=Pose2D(6.0, 5.25, 0.0)))
    assert reply.outcome == "arrived" and reply.closest_person is not None and reply.closest_person >= 0.5 - 1e-6, reply
    live.reset_one("r1", m.ResetRequest(inline=SALFORD))  # the world back as the scenario has it: nobody
    assert r2.human is None and r2.people == []


def test_a_reset_on_the_same_map_starts_only_that_robot_and_another_map_reloads_all(live):
    r1 = live.bodies["r1"].sim
    r1.navigate(m.NavigateRequest(pose=Pose2D(5.0, 1.0, 0.0)))
    moved, clock = live.poses()["r1"], r1.sim_time
    r1.world.remove_object("MilkBox0")  # as if delivered
    reply = live.reset_one("r2", m.ResetRequest(inline=SALFORD))
    assert live.poses()["r1"] == moved and r1.sim_time == clock  # r1 goes on where it is
    assert "MilkBox0" in r1.world.objects and reply.objects == ["MilkBox0"]
    assert math.dist((reply.robot.x, reply.robot.y), (START.x, START.y)) < 0.5 and live.bodies["r2"].sim.sim_time == 0.0
    kitchen = live.reset_one("r2", m.ResetRequest(scenario="exp2"))  # another map: every robot in it
    poses = live.poses()
    assert kitchen.env == "ipa-kitchen" and (poses["r2"].x, poses["r2"].y) == pytest.approx((kitchen.robot.x, kitchen.robot.y))
    assert r1.world.env.name == "ipa-kitchen" and "MilkBox0" in r1.world.objects
    assert r1.sim_time == 0.0 and math.dist((poses["r1"].x, poses["r1"].y), (0.0, 0.0)) < START_WITHIN + 0.01


def test_what_one_live_robot_carries_is_not_there_for_another_to_grasp():
    from services.sim.errors import SimFailure
    from services.sim.tests.test_simulation import OBJECT, exp1_region, ring_band

    fleet = Fleet(["r1", "r2"])
    try:
        for name in fleet.bodies:
            fleet.live(name)
        fleet.reset_one("r1", m.ResetRequest("exp1"))
        r1, r2 = fleet.bodies["r1"].sim, fleet.bodies["r2"].sim
        r1.navigate(m.NavigateRequest(region=m.RegionGoal(exp1_region(ring_band()), face=OBJECT)))
        r1.grasp(m.GraspRequest("MilkBox0"))
        r1.put_on_tray()
        with pytest.raises(SimFailure, match="MilkBox0 is with robot r1"):
            r2.grasp(m.GraspRequest("MilkBox0"))
        fleet.reset_one("r2", m.ResetRequest("exp1"))  # r2 starts afresh: r1 keeps its load
        assert r1.tray == ["MilkBox0"] and "MilkBox0" in r1.world.objects
    finally:
        fleet.close()


def test_an_unpaced_live_drive_lets_the_others_calls_in_and_shares_one_clock(live):
    """An unpaced drive takes the world's lock per step: r2's calls are answered while r1 is under way, and r2, idle
    meanwhile, joins the world's one clock (where r1's drive has got to), not its own."""
    import threading

    r1, r2 = live.bodies["r1"].sim, live.bodies["r2"].sim
    goal = Pose2D(5.0, 1.0, 0.0)  # through the hall to the study door: a drive of about a minute of sim time
    reply = {}
    drive = threading.Thread(target=lambda: reply.update(r=r1.navigate(m.NavigateRequest(pose=goal))))
    drive.start()
    seen = []
    while drive.is_alive():
        state = r2.state()  # answered between two of r1's steps
        if r1.drive is not None:
            seen.append((state.sim_time, live.poses()["r1"]))
    drive.join()
    assert reply["r"].outcome == "arrived" and seen, reply
    mid = [(t, p) for t, p in seen if math.dist((p.x, p.y), (START.x, START.y)) > 0.2 and math.dist((p.x, p.y), (goal.x, goal.y)) > 0.2]
    assert mid, seen  # r2 was served with r1 on its way, neither at its start nor at its goal
    assert 0.0 < mid[-1][0] < reply["r"].sim_time  # r2's clock is the world's: as far as r1's drive had come
    assert r2.state().sim_time == pytest.approx(r1.sim_time, abs=1e-6)  # idle since, it joins the world's now


def test_a_fleet_of_one_robot_loads_its_world():
    fleet = Fleet(["r1"])  # the fleet bench's baseline
    try:
        fleet.reset(Scenario("one", "salford-house", START, [MILK]), [START])
        assert fleet.poses() == {"r1": fleet.first.world.robot.base_pose()} and fleet.first.sim_time == 0.0
    finally:
        fleet.close()
