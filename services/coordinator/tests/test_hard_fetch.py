"""The coordinator in the hard world (issue 15), against the real services over Zenoh, doing what `srs bench fetch`
does in-process: it grounds per grasp type with the object's own yaw from its detection, detects again where it
stands and after a failed grasp, leaves out the grasp type that failed, and falls back to the thesis's HDZ-g (not
one type's ring on a side the clutter closes) when the clutter closes every type. The simulated robot's own
profile ("sim"), whose grasp types have their own rings (docs/clutter.md), on experiment 1's dishwasher."""

from __future__ import annotations

import math

import msgspec

from services.coordinator.tests.conftest import SimFaults, System
from services.coordinator.tests.test_coordinator_service import calls, finished, start
from shared.environment import GraspableObject, load_scenario
from shared.messages.coordinator import FetchResult, StartRequest, TaskStatus
from shared.messages.grounding import GRASP_TYPES, GraspReply
from shared.profile import load_profile

TARGET = (-2.95, 0.2)
FAILED_HALF_WIDTH_DEG = 12.0
"""A failed grasp closes its type this far either side of the bearing it failed from (docs/clutter.md)."""
SIDE_SQUARE_DEG = 6.0
"""A side grasp comes in only within this of square to a face of the object (docs/clutter.md)."""


def box(name: str, dx: float, dy: float, yaw: float = 0.0, h: float = 0.2) -> GraspableObject:
    """A 7 x 7 cm box on the dishwasher beside the target."""
    return GraspableObject(name, "Box", "Dishwasher0", TARGET[0] + dx, TARGET[1] + dy, 0.07, 0.07, h, yaw)


def fetch(system: System, name: str, milk_yaw: float, clutter: list[GraspableObject]) -> tuple[FetchResult, TaskStatus]:
    """Fetch experiment 1's milk box turned by `milk_yaw`, with `clutter` round it, grounding for the sim's robot."""
    exp1 = load_scenario("exp1")
    milk = msgspec.structs.replace(exp1.truth[0], yaw=milk_yaw)
    scenario = msgspec.structs.replace(exp1, name=name, truth=[milk, *clutter], belief=[milk])
    status = finished(system, start(system, StartRequest("MilkBox0", inline=scenario, profile="sim")))
    assert status.result is not None
    return status.result, status


def bearing(g: GraspReply) -> float:
    """The bearing (deg) from the object to the grounded pose."""
    return math.degrees(math.atan2(g.pose.y - g.object.y, g.pose.x - g.object.x))


def off_square(bearing_deg: float, yaw: float) -> float:
    """How far (deg) a bearing is from square to a face of an object at `yaw`."""
    return abs((bearing_deg - yaw + 45.0) % 90.0 - 45.0)


def test_a_side_grasp_is_grounded_square_to_the_object_yaw_the_detection_gives(system: System) -> None:
    result, _ = fetch(system, "milk-turned", 30.0, [box("Box1", 0.0, 0.18)])
    first = result.groundings[0]
    assert first.open_types == ["front"]
    assert off_square(bearing(first), 30.0) <= SIDE_SQUARE_DEG + 1.0, f"front grounded at bearing {bearing(first):.1f} deg"


def test_a_failed_grasp_is_detected_again_and_its_type_grounded_elsewhere_or_another(system: System, faults: SimFaults) -> None:
    faults.failing_grasps = 1
    result, status = fetch(system, "milk-retry", 0.0, [box("Box1", 0.0, 0.18)])
    assert result.grasp_attempts >= 2
    flow = calls(status)
    failed = flow.index("sim.grasp")
    assert flow[failed + 1:failed + 3] == ["sim.detect", "kb.update"], flow[failed:]
    first, again = result.groundings[0], result.groundings[1]
    assert first.open_types == ["front"]
    assert again.open_types != ["front"] or abs((bearing(again) - bearing(first) + 180.0) % 360.0 - 180.0) > FAILED_HALF_WIDTH_DEG
    assert any(s.call == "grounding-grasp.ground" and " round failed front from " in s.detail for s in status.steps)


def test_clutter_closing_every_type_even_without_the_sweep_falls_back_to_the_hdz_g_not_one_types_ring(system: System) -> None:
    heights = {0: 0.12, 50: 0.12, 100: 0.22, 150: 0.22, 210: 0.22, 260: 0.22, 310: 0.12}  # low on the side it is seen from
    around = [box(f"Box{k}", 0.12 * math.cos(math.radians(a)), 0.12 * math.sin(math.radians(a)), 0.0, h)
              for k, (a, h) in enumerate(heights.items())]
    result, status = fetch(system, "milk-walled-in", 0.0, around)
    assert result.groundings, result.reason
    grounded = result.groundings[0]
    assert grounded.open_types == list(GRASP_TYPES), "the thesis's construction: every type open"
    hdz = load_profile("sim").layer_at(grounded.object.z)
    d = math.dist((grounded.pose.x, grounded.pose.y), (grounded.object.x, grounded.object.y))
    assert d <= hdz.r_c + hdz.support + 1e-6, f"the base sent {d:.2f} m off, past the HDZ-g ring"
    asked = [s for s in status.steps if s.call == "grounding-grasp.ground"]
    assert [s.ok for s in asked[:3]] == [False, False, True], "the cluttered grounding fails, without the sweep too, and the fallback answers"
    assert asked[1].detail.endswith("without the sweep")


def test_the_reach_is_checked_against_the_ring_of_the_type_grounded(system: System) -> None:
    result, _ = fetch(system, "milk-front", 0.0, [box("Box1", 0.0, 0.18)])
    assert result.groundings[0].open_types == ["front"]
    assert result.reach_checks and result.reach_checks[0].grasp_here, result.reach_checks
    assert result.regroundings == 0 and result.outcome == "succeeded", result.reason


def test_sensor_errors_past_the_hdz_g_margin_are_held_to_the_layers_error_budget(system: System) -> None:
    """e = 8 cm is more than the sim robot's HDZ-g leaves (s - p under 3 cm at this height): the grounding would
    refuse it (eq. 5.9); held to the layer's budget, as the benchmark does, the fetch grounds and grasps."""
    exp1 = load_scenario("exp1")
    request = StartRequest("MilkBox0", inline=msgspec.structs.replace(exp1, name="milk-noisy", e_nav=0.05, e_obj=0.03),
                           profile="sim", e_nav=0.05, e_obj=0.03)
    status = finished(system, start(system, request))
    assert status.result is not None and status.result.outcome == "succeeded", status.result
    assert all(s.ok for s in status.steps if s.call == "grounding-grasp.ground")
