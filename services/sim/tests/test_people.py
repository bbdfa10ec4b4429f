"""People walking through the home during a task (issue 15 §3): scenario data, seen by the human sensing; the
base yields to keep 0.5 m from them, drives round those who stand in its way, gives way to those who wait for it,
paced or not, and gives up, "blocked", when one stands at its goal past its patience."""

from __future__ import annotations

import math
from collections.abc import Sequence

import msgspec
import numpy as np
import pytest
import shapely

from services.sim.bench import SEARCH_POSE
from services.sim.crowd import CLEARANCE, PATIENCE_S, PERSONAL_GAP, CrowdDrive, stand_among
from services.sim.errors import SimFailure
from services.sim.human import HumanWalk
from services.sim.navigation import FREE, Disc, NavMap, Path
from services.sim.robot import BASE_RADIUS
from services.sim.simulation import Simulation
from services.sim.timing import TimeModel
from shared.environment import Walker, load_environment, load_scenario
from shared.geometry import Point2, Pose2D
from shared.messages import sim as m

CROSSING = Walker("Anna", Point2.of([(-1.0, -1.2), (-1.0, 1.2)]), speed=0.5, start_s=5.0)
"""Crosses the robot's way from the origin to the search pose of experiment 1 as it gets there."""


@pytest.fixture(scope="module")
def sim() -> Simulation:
    s = Simulation()
    yield s
    s.close()


STANDING = Walker("Dora", Point2.of([(-1.2, 0.3), (-1.2, 0.31)]), pauses=[300.0])
"""Stands on the straight way from the origin to the search pose, with room to pass her."""
HEAD_ON = Walker("Eve", Point2.of([(-2.2, 0.1), (1.5, 0.0)]), speed=0.6, start_s=3.0)
"""Walks from the search pose through the robot's start: someone has to give way."""


def run(sim: Simulation, *people: Walker) -> m.NavigateReply:
    sim.reset(m.ResetRequest(inline=msgspec.structs.replace(load_scenario("exp1"), people=list(people))))
    return sim.navigate(m.NavigateRequest(pose=SEARCH_POSE))


def test_the_base_waits_for_a_person_crossing_and_keeps_its_distance(sim: Simulation) -> None:
    alone = run(sim)
    crossed = run(sim, CROSSING)
    assert crossed.outcome == "arrived" and crossed.duration_s > alone.duration_s + 1.0
    assert crossed.closest_person is not None and crossed.closest_person >= CLEARANCE - 0.05
    assert sim.closest_person == crossed.closest_person > 0, "never touched"
    far = run(sim, Walker("Ben", Point2.of([(-1.0, -1.2), (-1.0, 1.2)]), speed=0.5, start_s=60.0))
    assert far.duration_s == pytest.approx(alone.duration_s, abs=0.11), "someone who comes later changes nothing"


def test_a_person_standing_in_the_way_blocks_after_the_patience(sim: Simulation) -> None:
    standing = Walker("Carl", Point2.of([(-1.6, 0.1), (-1.6, 0.12)]), pauses=[300.0])
    reply = run(sim, standing)
    assert reply.outcome == "blocked" and reply.blocked_by == "Carl"
    assert reply.duration_s > PATIENCE_S
    assert math.hypot(reply.pose.x + 1.6, reply.pose.y - 0.1) >= 0.3 + 0.25 + CLEARANCE - 0.05


def test_the_human_sensing_sees_every_walker_with_their_velocity(sim: Simulation) -> None:
    sim.reset(m.ResetRequest(inline=msgspec.structs.replace(load_scenario("exp1"), people=[msgspec.structs.replace(CROSSING, start_s=0.0)])))
    seen = sim.sense_human()
    (anna,) = seen.people
    assert anna.name == "Anna" and anna.walking
    assert anna.vx == pytest.approx(0.0, abs=1e-6) and anna.vy == pytest.approx(0.5, abs=1e-6)


def test_the_base_drives_round_a_person_standing_in_its_way(sim: Simulation) -> None:
    alone = run(sim)
    reply = run(sim, STANDING)
    assert reply.outcome == "arrived" and reply.length > alone.length + 0.3, "a detour, not a wait"
    assert reply.closest_person is not None and reply.closest_person >= CLEARANCE - 0.01
    for a, b in zip(reply.path, reply.path[1:]):
        seg = shapely.LineString([(a.x, a.y), (b.x, b.y)])
        assert seg.distance(shapely.Point(-1.2, 0.31)) >= 0.3 + 0.25 + CLEARANCE - 0.06


def test_the_base_gives_way_to_a_person_walking_at_it_and_both_get_there(sim: Simulation) -> None:
    reply = run(sim, HEAD_ON)
    assert reply.outcome == "arrived" and reply.closest_person is not None and reply.closest_person > 0
    (eve,) = sim.people
    assert not eve.walking(sim.sim_time) and eve.position(sim.sim_time) == (1.5, 0.0), "she got through too"


def test_the_walk_human_person_is_yielded_to_as_any_walker(sim: Simulation) -> None:
    alone = run(sim)
    sim.reset(m.ResetRequest("exp1"))
    sim.walk_human(m.HumanWalkRequest(CROSSING.route, CROSSING.speed, CROSSING.start_s))
    reply = sim.navigate(m.NavigateRequest(pose=SEARCH_POSE))
    assert reply.outcome == "arrived" and reply.duration_s > alone.duration_s + 1.0
    assert reply.closest_person is not None and reply.closest_person > 0
    assert sim.sense_human().people[0].name == "person"


def test_a_paced_drive_among_people_steps_as_the_unpaced_one() -> None:
    unpaced = run_with(Simulation(), HEAD_ON)
    paced = run_with(Simulation(pace=40.0), HEAD_ON)
    assert paced.outcome == unpaced.outcome == "arrived"
    assert paced.duration_s == pytest.approx(unpaced.duration_s, abs=1e-6)
    assert paced.closest_person == pytest.approx(unpaced.closest_person)


def run_with(sim: Simulation, *people: Walker) -> m.NavigateReply:
    """One drive in a simulation of its own, closed afterwards."""
    try:
        return run(sim, *people)
    finally:
        sim.close()


def test_the_base_never_moves_nearer_than_its_clearance_to_anyone_among_random_walkers() -> None:
    nav = NavMap(load_environment("ipa-kitchen"), BASE_RADIUS)
    centres = [(float(nav.cx[i, j]), float(nav.cy[i, j])) for i, j in np.argwhere(nav.state == FREE)]
    south = [c for c in centres if -2.0 < c[0] < -0.5 and -1.5 < c[1] < -0.5]
    north = [c for c in centres if -2.0 < c[0] < -0.5 and 0.6 < c[1] < 1.5]
    rng = np.random.default_rng(7)
    goal = SEARCH_POSE

    def replan(here: Pose2D, discs: Sequence[Disc]) -> tuple[Path, Pose2D] | None:
        try:
            return nav.avoiding(discs).to_pose((here.x, here.y), (goal.x, goal.y)), goal
        except SimFailure:
            return None

    near = 0
    for k in range(12):
        walks = []
        for n in range(2):
            a, b = south[rng.integers(len(south))], north[rng.integers(len(north))]
            route = nav.to_pose(a, b).points if n else nav.to_pose(b, a).points
            walks.append(HumanWalk(tuple(route), float(rng.uniform(0.3, 1.2)), float(rng.uniform(0.0, 25.0)), name=f"P{k}{n}"))
        crowd = CrowdDrive(nav.to_pose((0.0, 0.0), (goal.x, goal.y)), goal, Pose2D(0.0, 0.0, 0.0), True, TimeModel(), 0.0, walks, nav, replan)
        while crowd.step():
            pass
        assert crowd.closer_moves == 0, f"drive {k}: the base moved towards someone {crowd.closer_moves} times"
        assert crowd.closest > 0, f"drive {k}: touched"
        near += crowd.closest < CLEARANCE
    assert near >= 4, "people came close often enough to tell"


def test_a_person_the_standing_robot_keeps_from_their_way_turns_back_after_a_while() -> None:
    walk = HumanWalk(((-2.0, 0.0), (2.0, 0.0)), 0.8, 0.0, name="Finn")
    (after,), closest = stand_among([walk], (0.0, 0.0), 0.0, 40.0, BASE_RADIUS)
    assert closest >= PERSONAL_GAP - 1e-9, "they stopped short of the robot"
    assert after.position(40.0) == (-2.0, 0.0), "and went back where they came from"
    here, home = walk.turned_back(1.0).path
    assert here == pytest.approx((-1.2, 0.0)) and home == (-2.0, 0.0)


def test_a_drive_watching_for_people_ends_as_one_comes_into_its_way_and_not_for_one_there_at_its_start(sim: Simulation) -> None:
    sim.reset(m.ResetRequest(inline=msgspec.structs.replace(load_scenario("exp1"), people=[CROSSING])))
    watched = sim.navigate(m.NavigateRequest(pose=SEARCH_POSE, watch_people=True))
    assert watched.outcome == "entered" and watched.blocked_by == "Anna"
    assert watched.closest_person is not None and watched.closest_person > 0
    alone = run(sim)
    assert watched.duration_s < alone.duration_s, "it ends as she comes, not at the goal"
    assert run(sim, CROSSING).outcome == "arrived", "without watching the base waits for her and goes on"
    sim.reset(m.ResetRequest(inline=msgspec.structs.replace(load_scenario("exp1"), people=[STANDING])))
    assert sim.navigate(m.NavigateRequest(pose=SEARCH_POSE, watch_people=True)).outcome == "arrived", "Dora stood there from the start"


def test_moves_near_another_robot_are_counted_apart_from_moves_near_people() -> None:
    nav = NavMap(load_environment("ipa-kitchen"), BASE_RADIUS)
    goal = SEARCH_POSE
    behind = HumanWalk(((BASE_RADIUS + 0.25 + 0.1, 0.0),), 0.0, 0.0, name="close")
    ahead = HumanWalk(((-(BASE_RADIUS + 0.25 + 0.3), 0.0),), 0.0, 0.0, name="ahead")

    def drive(robots: frozenset[str]) -> CrowdDrive:
        """The base leaving the one standing close behind it towards the other standing ahead, within its clearance."""
        crowd = CrowdDrive(nav.to_pose((0.0, 0.0), (goal.x, goal.y)), goal, Pose2D(0.0, 0.0, 180.0), True, TimeModel(), 0.0,
                           [behind, ahead], nav, lambda here, discs: None, patience=3.0, robots=robots)
        while crowd.step():
            pass
        return crowd

    robot_ahead = drive(frozenset({"ahead"}))
    assert robot_ahead.closer_robot_moves > 0 and robot_ahead.closer_moves == 0  # nearer the robot only: no person
    person_ahead = drive(frozenset({"close"}))
    assert person_ahead.closer_moves > 0 and person_ahead.closer_robot_moves == 0  # nearer the person, off the robot
    assert person_ahead.closer_moves == robot_ahead.closer_robot_moves  # the same steps, counted for whom they near
