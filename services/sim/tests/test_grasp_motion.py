"""The grasp as a motion on the real PyBullet world: its phases and their time, steps of at most 2 degrees and
1 cm, physics that lifts a held object, and failures that name their phase and what stopped them."""

from __future__ import annotations

import math

import msgspec
import numpy as np
import pybullet as p
import pytest

from services.sim.arm_motion import CART_STEP, JOINT_STEP
from services.sim.bench import OBJECT, exp1_region, ring_band
from services.sim.errors import SimFailure
from services.sim.grasp_motion import Failed, GraspMotion
from services.sim.simulation import Simulation
from shared.environment import GraspableObject, Scenario, load_scenario
from shared.geometry import Pose2D
from shared.messages import sim as m
from shared.profile import load_profile

PHASES = ["plan", "to pre-grasp", "approach", "close", "lift", "retreat"]


@pytest.fixture(scope="module")
def sim() -> Simulation:
    s = Simulation()
    yield s
    s.close()


def at_the_dishwasher(sim: Simulation, *others: GraspableObject) -> None:
    """Experiment 1 with extra objects on the dishwasher, the base driven into the grasp region."""
    scenario = load_scenario("exp1")
    sim.reset(m.ResetRequest(inline=msgspec.structs.replace(scenario, truth=[*scenario.truth, *others])))
    sim.navigate(m.NavigateRequest(region=m.RegionGoal(exp1_region(ring_band()), face=OBJECT)))


def test_the_grasp_runs_its_phases_on_the_sim_clock_and_lifts_the_milk(sim: Simulation) -> None:
    at_the_dishwasher(sim)
    before, table = sim.sim_time, sim.world.object_position("MilkBox0").z
    reply = sim.grasp(m.GraspRequest("MilkBox0", "front"))
    assert [ph.name for ph in reply.phases] == PHASES
    assert all(ph.duration_s > 0 for ph in reply.phases)
    assert math.isclose(sum(ph.duration_s for ph in reply.phases), reply.duration_s)
    assert math.isclose(sim.sim_time - before, reply.duration_s)
    assert "2 fingers" in reply.phases[3].detail
    milk, base = sim.world.object_position("MilkBox0"), sim.world.robot.base_pose()
    assert milk.z > table and math.hypot(milk.x - base.x, milk.y - base.y) < 0.45, "carried over the back of the base"
    robot = sim.world.robot
    touching = [bool(p.getContactPoints(bodyA=robot.body, bodyB=sim.world.objects["MilkBox0"], linkIndexA=f, physicsClientId=robot.client)) for f in robot.fingers]
    assert touching == [True, True], "held by the two fingers, not glued"


def test_every_step_is_at_most_2_degrees_and_1_cm(sim: Simulation) -> None:
    at_the_dishwasher(sim)
    world = sim.world
    motion = GraspMotion(world.robot, world.names, world.objects["MilkBox0"], 0.2)
    plan = motion.plan("front")
    segments = [plan.to_pregrasp, plan.approach, plan.lift, plan.back, plan.retreat]
    path = np.array([world.robot.arm()] + [q for s in segments for q in s])
    assert np.abs(np.diff(path, axis=0)).max() <= JOINT_STEP + 1e-9
    for line in (plan.approach, plan.lift, plan.back):
        tips = []
        for q in line:
            world.robot.set_arm(q)
            tips.append(world.robot.link_pose(world.robot.gripper)[0])
        assert max(math.dist(a, b) for a, b in zip(tips, tips[1:])) <= CART_STEP + 1e-3
    assert 0.08 <= plan.pregrasp <= 0.12


def test_a_box_in_the_way_blocks_the_approach_and_is_named(sim: Simulation) -> None:
    milk = load_scenario("exp1").truth[0]
    base_x = -2.13  # the region lies on the +x side of the milk: the front approach comes from there
    box = GraspableObject("Cereal0", "Cereal", "Dishwasher0", milk.x + 0.09, milk.y, 0.05, 0.16, 0.25)
    assert box.x < base_x
    at_the_dishwasher(sim, box)
    with pytest.raises(SimFailure) as err:
        sim.grasp(m.GraspRequest("MilkBox0", "front"))
    assert err.value.code == "unreachable"
    assert "front: " in err.value.message and "Cereal0" in err.value.message
    phase = err.value.message.split("front: ")[1].split(":")[0]
    assert phase in ("grasp pose", "approach", "to pre-grasp", "pre-grasp"), err.value.message


def test_a_weak_grip_slips_on_the_lift(sim: Simulation) -> None:
    at_the_dishwasher(sim)
    world = sim.world
    motion = GraspMotion(world.robot, world.names, world.objects["MilkBox0"], 0.2, grip_force=2.0)
    plan = motion.plan("front")
    with pytest.raises(Failed) as err:
        motion.run(plan, sim.time)
    assert err.value.phase == "lift" and "slipped" in err.value.reason, err.value
    assert [ph.name for ph in err.value.done] == ["to pre-grasp", "approach", "close", "lift"]
    assert world.object_position("MilkBox0").z < 1.0


@pytest.mark.parametrize(("off_square", "holds"), [(0.0, True), (30.0, True), (39.0, False)])
def test_a_top_grasp_holds_near_square_and_drops_far_off_it(off_square: float, holds: bool) -> None:
    """The fingers pinch the milk box from above across the base's bearing: within about 33 deg of square to its faces
    they hold it to the carry pose; at 39 deg they close on its vertical edges, it pivots and is dropped on the way
    (what services/grounding/clutter.py's TOP_SQUARE_TOL_DEG is read off)."""
    milk = GraspableObject("MilkBox0", "MilkBox", "Dresser1", 2.851, 0.347, 0.07, 0.07, 0.2)
    sim = Simulation()
    try:
        sim.reset(m.ResetRequest(inline=Scenario("top-square", "salford-house", Pose2D(5.0, 1.0, 90.0), [milk])))
        a = math.radians(90.0 + off_square)
        x, y = milk.x + 0.65 * math.cos(a), milk.y + 0.65 * math.sin(a)
        facing = math.degrees(math.atan2(milk.y - y, milk.x - x)) + load_profile("sim").working_direction_deg
        sim.world.robot.set_base(Pose2D(x, y, facing))
        if holds:
            assert sim.grasp(m.GraspRequest("MilkBox0", "top")).grasp_type == "top"
        else:
            with pytest.raises(SimFailure, match="dropped on the retreat"):
                sim.grasp(m.GraspRequest("MilkBox0", "top"))
    finally:
        sim.close()
