"""People in the grasp region (issue 15 §3), against the real services over Zenoh: the coordinator grounds among
the people it senses, grounds again when one keeps the base out of the region, and fails saying who when one
stands there past the task's patience; nobody is ever touched."""

from __future__ import annotations

import msgspec

from services.coordinator.tests.conftest import System
from services.coordinator.tests.test_coordinator_service import calls, finished, start
from shared.environment import Walker, load_scenario
from shared.geometry import Point2
from shared.messages.coordinator import FetchResult, StartRequest

IN_THE_REGION = (-1.5, 0.2)
"""Beside experiment 1's grasp region at the dishwasher (x about -2.12, y -0.03 to 0.43): within 0.5 m of all of it."""


def walker(stand_s: float) -> Walker:
    """Sets off as the robot has grounded its grasp at the search pose (about 35 s in), comes to stand by the
    region for `stand_s` as the robot is about to drive in, then walks on."""
    return Walker("Anna", Point2.of([(-1.0, 1.2), IN_THE_REGION, (-1.0, -1.2)]), speed=0.5, pauses=[0.0, stand_s], start_s=35.0)


def fetch(system: System, stand_s: float, patience_s: float = 60.0, at_once: bool = True) -> tuple[FetchResult, list[str]]:
    """Fetch experiment 1's milk with Anna coming to stand by the region; `at_once`: ground again as she comes."""
    scenario = msgspec.structs.replace(load_scenario("exp1"), name="exp1-people", people=[walker(stand_s)])
    request = StartRequest("MilkBox0", inline=scenario, approach="pose", people_patience_s=patience_s, reground_on_people=at_once)
    status = finished(system, start(system, request))
    assert status.result is not None
    return status.result, calls(status)


def test_a_person_standing_a_while_by_the_region_makes_the_coordinator_ground_again_and_succeed(system: System) -> None:
    result, flow = fetch(system, stand_s=14.0, at_once=False)
    assert result.outcome == "succeeded", result.reason
    assert result.people_regroundings >= 1
    assert flow.count("grounding-grasp.ground") >= 2 and "sim.sense_human" in flow
    assert result.closest_person is not None and result.closest_person > 0, "nobody touched"


def test_a_person_standing_by_the_region_past_the_patience_fails_the_fetch_saying_who(system: System) -> None:
    result, _ = fetch(system, stand_s=300.0, patience_s=5.0, at_once=False)
    assert result.outcome == "failed"
    assert result.reason.startswith("Anna stood in the grasp region of MilkBox0") and "patience of 5 s" in result.reason
    assert result.closest_person is not None and result.closest_person > 0, "nobody touched"


def test_a_paced_simulator_holds_the_base_back_from_the_person_the_same_way(paced: System) -> None:
    result, flow = fetch(paced, stand_s=300.0, patience_s=5.0, at_once=False)
    assert result.outcome == "failed" and result.reason.startswith("Anna stood in the grasp region of MilkBox0"), result.reason
    assert flow.count("grounding-grasp.ground") == 1
    assert result.closest_person is not None and result.closest_person > 0, "nobody touched"


def test_a_person_stepping_into_the_region_makes_the_coordinator_ground_again_at_once(system: System) -> None:
    """Anna stands by the region only 4 s, less than the drive's wait: the coordinator grounds again around her as
    she comes, rather than only after being held up."""
    result, flow = fetch(system, stand_s=4.0)
    assert result.outcome == "succeeded", result.reason
    assert result.people_regroundings >= 1 and flow.count("grounding-grasp.ground") >= 2
    waited, _ = fetch(system, stand_s=4.0, at_once=False)
    assert waited.outcome == "succeeded" and waited.people_regroundings == 0, "without it the base waits for her"
    assert result.closest_person is not None and result.closest_person > 0, "nobody touched"


def test_a_person_keeping_the_base_from_the_scan_pose_makes_it_drive_there_again(system: System) -> None:
    """As `srs bench fetch` does: Anna stands by experiment 1's only scan pose, (-2.30, 0.16), for a minute, longer than
    the simulator's patience; the search drives there again (at most `scan_retries` times) rather than pass the pose
    over, and finds the milk from it once she has walked on (before, the workspace was reported empty)."""
    anna = Walker("Anna", Point2.of([(-1.7, 0.16), (-1.0, 1.2)]), pauses=[60.0])
    scenario = msgspec.structs.replace(load_scenario("exp1"), name="exp1-scan-blocked", people=[anna])
    status = finished(system, start(system, StartRequest("MilkBox0", inline=scenario)))
    assert status.result is not None and status.result.outcome == "succeeded", status.result.reason
    first_look = next(k for k, s in enumerate(status.steps) if s.call == "sim.detect")
    drives = [s.detail for s in status.steps[:first_look] if s.call == "sim.navigate"]
    assert 2 <= len(drives) <= 1 + StartRequest("").scan_retries and set(drives) == {"move to (-2.30, 0.16, 0°)"}, drives
    assert status.result.replans == 0 and status.result.found_from is not None
    assert status.result.closest_person is not None and status.result.closest_person > 0, "nobody touched"
