"""People walking through the home during a task (issue 15 §3): scenario data, seen by the human sensing; the
base yields to keep 0.5 m from them and gives up, "blocked", when one stands in its way past its patience."""

from __future__ import annotations

import math

import msgspec
import pytest

from services.sim.bench import SEARCH_POSE
from services.sim.crowd import CLEARANCE, PATIENCE_S
from services.sim.simulation import Simulation
from shared.environment import Walker, load_scenario
from shared.geometry import Point2
from shared.messages import sim as m

CROSSING = Walker("Anna", Point2.of([(-1.0, -1.2), (-1.0, 1.2)]), speed=0.5, start_s=5.0)
"""Crosses the robot's way from the origin to the search pose of experiment 1 as it gets there."""


@pytest.fixture(scope="module")
def sim() -> Simulation:
    s = Simulation()
    yield s
    s.close()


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
