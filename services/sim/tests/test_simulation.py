"""The simulator core on the real PyBullet world: the experiment-1 fetch and every typed failure."""

from __future__ import annotations

import math

import pytest

from services.sim.bench import OBJECT, SEARCH_POSE, exp1_region, ring_band
from services.sim.errors import SimFailure
from services.sim.grasping import GraspSolver
from services.sim.simulation import Simulation
from shared.environment import GraspableObject, Scenario, load_scenario
from shared.geometry import Point2, Pose2D
from shared.messages import sim as m


@pytest.fixture(scope="module")
def sim() -> Simulation:
    s = Simulation()
    yield s
    s.close()


def test_experiment_1_fetch_and_carry(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    durations = [sim.navigate(m.NavigateRequest(pose=SEARCH_POSE)).duration_s]
    seen = sim.detect(m.DetectRequest("MilkBox0"))
    durations.append(seen.duration_s)
    milk = seen.detections[0]
    assert math.hypot(milk.x - OBJECT[0], milk.y - OBJECT[1]) <= 0.005 + 1e-9
    into = sim.navigate(m.NavigateRequest(region=m.RegionGoal(exp1_region(ring_band()), face=(milk.x, milk.y))))
    assert not into.exact and into.duration_s < 10.0
    durations.append(into.duration_s)
    grasp = sim.grasp(m.GraspRequest("MilkBox0"))
    assert grasp.grasp_type in ("front", "top", "left", "right") and len(grasp.joints) == 7
    tray = sim.put_on_tray()
    assert tray.tray == ["MilkBox0"]
    durations += [grasp.duration_s, tray.duration_s]
    durations.append(sim.navigate(m.NavigateRequest(pose=Pose2D(1.97, -0.7, 180.0))).duration_s)
    delivered = sim.deliver(m.DeliverRequest("order"))
    durations.append(delivered.duration_s)
    assert delivered.objects == ["MilkBox0"]
    assert math.isclose(delivered.sim_time, sum(durations))
    assert "MilkBox0" not in sim.world.objects


def test_held_object_travels_with_the_gripper(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    sim.navigate(m.NavigateRequest(region=m.RegionGoal(exp1_region(ring_band()), face=OBJECT)))
    sim.grasp(m.GraspRequest("MilkBox0"))
    sim.navigate(m.NavigateRequest(pose=Pose2D(0.0, 0.0, 0.0)))
    milk = sim.world.object_position("MilkBox0")
    grip, _ = sim.world.robot.link_pose(sim.world.robot.gripper)
    assert math.dist((milk.x, milk.y, milk.z), grip) < 0.01
    assert math.hypot(milk.x, milk.y) < 1.0


def test_localise_is_within_e_nav(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp2"))
    for _ in range(50):
        est = sim.localise().pose
        assert math.hypot(est.x, est.y) <= 0.02 + 1e-9
    assert sim.state().pose == Pose2D(0.0, 0.0, 0.0)


def test_exact_pose_costs_the_final_alignment(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    sim.navigate(m.NavigateRequest(pose=SEARCH_POSE))
    exact = sim.navigate(m.NavigateRequest(pose=Pose2D(-2.11, 0.2, 0.0)))
    sim.navigate(m.NavigateRequest(pose=SEARCH_POSE))
    region = sim.navigate(m.NavigateRequest(region=m.RegionGoal(exp1_region(ring_band()), face=OBJECT)))
    assert exact.duration_s > region.duration_s + 15.0


def test_unknown_scenario_is_refused(sim: Simulation) -> None:
    with pytest.raises(SimFailure) as err:
        sim.reset(m.ResetRequest("exp9"))
    assert err.value.code == "not_found" and "exp1" in err.value.message


def test_object_on_unknown_furniture_is_refused(sim: Simulation) -> None:
    bad = Scenario("bad", "ipa-kitchen", Pose2D(0, 0, 0), [GraspableObject("X", "MilkBox", "Shelf9", 0, 0, 0.1, 0.1, 0.1)])
    with pytest.raises(SimFailure, match="Shelf9"):
        sim.reset(m.ResetRequest(inline=bad))


def test_navigation_failures_are_typed(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    with pytest.raises(SimFailure, match="Table0") as err:
        sim.navigate(m.NavigateRequest(pose=Pose2D(0.65, 1.21, 0.0)))
    assert err.value.code == "unreachable"
    with pytest.raises(SimFailure) as err:
        sim.navigate(m.NavigateRequest(region=m.RegionGoal(Point2.of([(-3.4, 0.0), (-3.0, 0.0), (-3.0, 0.3)]))))
    assert err.value.code == "bad_request"
    with pytest.raises(SimFailure, match="exactly one"):
        sim.navigate(m.NavigateRequest())
    assert sim.state().pose == Pose2D(0.0, 0.0, 0.0)


def test_out_of_reach_grasp_gives_the_reasons(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    with pytest.raises(SimFailure) as err:
        sim.grasp(m.GraspRequest("MilkBox0"))
    assert err.value.code == "unreachable" and "front:" in err.value.message and "no IK solution" in err.value.message
    with pytest.raises(SimFailure) as err:
        sim.grasp(m.GraspRequest("Cup7"))
    assert err.value.code == "not_found"


def test_grasp_through_furniture_is_rejected(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    sim.world.robot.set_base(Pose2D(-2.35, 1.36, 0.0))
    check = GraspSolver(sim.world.robot, sim.world.names).check("front", (-3.12, 1.36, 1.0))
    assert not check.ok and check.reason == "arm collides with Fridge0"


def test_object_not_in_view(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    with pytest.raises(SimFailure) as err:
        sim.detect(m.DetectRequest("MilkBox0"))
    assert err.value.code == "not_found" and "not in view" in err.value.message


def test_occluded_object_is_not_seen() -> None:
    milk = GraspableObject("MilkBox0", "MilkBox", "Table0", 0.65, 1.3, 0.07, 0.07, 0.2)
    tall = GraspableObject("Cereal0", "Cereal", "Table0", 0.65, 0.9, 0.2, 0.1, 0.6)
    scenario = Scenario("occluded", "ipa-kitchen", Pose2D(0.65, 0.16, -90.0), [milk, tall], e_obj=0.0)
    sim = Simulation()
    try:
        sim.reset(m.ResetRequest(inline=scenario))
        assert [d.name for d in sim.detect(m.DetectRequest()).detections] == ["Cereal0"]
        sim.reset(m.ResetRequest(inline=Scenario("clear", "ipa-kitchen", Pose2D(0.65, 0.16, -90.0), [milk])))
        assert [d.name for d in sim.detect(m.DetectRequest()).detections] == ["MilkBox0"]
    finally:
        sim.close()


def test_tray_and_delivery_failures(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    with pytest.raises(SimFailure, match="holds nothing"):
        sim.put_on_tray()
    with pytest.raises(SimFailure, match="nothing on the tray"):
        sim.deliver(m.DeliverRequest("order"))
    with pytest.raises(SimFailure) as err:
        sim.deliver(m.DeliverRequest("attic"))
    assert err.value.code == "not_found"


def test_human_walks_the_path_in_sim_time(sim: Simulation) -> None:
    sim.reset(m.ResetRequest("exp1"))
    with pytest.raises(SimFailure):
        sim.sense_human()
    walk = sim.walk_human(m.HumanWalkRequest(Point2.of([(1.0, -1.0), (1.0, 1.0)]), speed=0.5))
    assert walk.end_time == pytest.approx(4.0)
    sim.localise()
    seen = sim.sense_human()
    assert seen.walking and seen.y == pytest.approx(-1.0 + 0.5 * sim.sim_time)
    sim.navigate(m.NavigateRequest(pose=SEARCH_POSE))
    assert not sim.sense_human().walking and sim.sense_human().y == pytest.approx(1.0)


@pytest.mark.parametrize("speed", [0.0, 2.2e-311, 0.001])
def test_a_walk_too_slow_to_end_is_a_bad_request(sim: Simulation, speed: float) -> None:
    """A near-zero speed would put the walk's end at an infinite time, a reply that breaks its own type."""
    sim.reset(m.ResetRequest("exp1"))
    with pytest.raises(SimFailure, match="at least 0.01 m/s") as err:
        sim.walk_human(m.HumanWalkRequest(Point2.of([(-14.5, -0.5), (0.0, 0.8)]), speed=speed))
    assert err.value.code == "bad_request"


def test_actions_before_reset_are_unavailable() -> None:
    sim = Simulation()
    with pytest.raises(SimFailure) as err:
        sim.localise()
    assert err.value.code == "unavailable"


def test_inline_scenario_seeds_the_noise() -> None:
    sim = Simulation()
    try:
        a = [sim.reset(m.ResetRequest(inline=load_scenario("exp2"))) and sim.localise().pose for _ in range(2)]
        assert a[0] == a[1]
    finally:
        sim.close()
