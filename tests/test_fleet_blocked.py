"""A fleet robot standing still in the only way: on `srs up --robots r1,r2` (one sim process, one world) r2 stands
in the study door while r1, in the study, fetches the desk's bottle; r1's coordinator grasps it, drives towards the
user up to r2, waits its patience there (no way round, and r2, not driving, has no right of way to make way for:
the hand-over drive's 120 s, sim time, unpaced) and fails the task naming the robot (outcome "blocked_by_robot"), not
a person; nothing is grounded again round people. And r1, outside the study, sent for that bottle: every scan
pose of the desk is behind r2, so r1 passes them over, waits for r2 and scans again, then fails naming r2 and where
it stands: the bottle is not reported missing, and the KB still has it on the desk."""

from __future__ import annotations

import math
import re

from shared.environment import Scenario, load_environment
from shared.geometry import Pose2D
from shared.messages.coordinator import FetchResult, StartReply, StartRequest, TaskRequest, TaskStatus
from shared.messages.kb import LocationRequest, ObjectInfo
from shared.messages.sim import ResetReply, ResetRequest
from shared.rpc import Client
from shared.testing import free_port, rpc_client, stop_process, until
from tests.netns import spawn
from tests.test_fleet import SERVER_SIDE, _alive, _srs

HOUSE = load_environment("salford-house")
DOOR = Pose2D(6.0, 2.0, 0.0)
"""The study door of salford-house (1.2 m between the walls at x = 6): a standing base there leaves no way by."""
HALL = Pose2D(4.8, 2.0, 0.0)
"""Outside the study, before its door."""


def test_a_robot_standing_in_the_only_way_fails_the_others_task_naming_it(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = spawn(_srs("up", "--robots", "r1,r2", "--listen", endpoint, "--data-root", str(tmp_path)), tmp_path / "up.out")
    try:
        wanted = SERVER_SIDE | {f"{s}/{r}" for s in ("sim", "coordinator") for r in ("r1", "r2")}
        until(lambda: _alive(endpoint) >= wanted, 300, "both robots' services", every=1.0)
        with rpc_client(endpoint) as client:
            r2 = client.call("sim/r2", "reset", ResetRequest(inline=Scenario("in-the-door", HOUSE.name, DOOR, HOUSE.objects)),
                             ResetReply, timeout=120).robot
            assert math.dist((r2.x, r2.y), (DOOR.x, DOOR.y)) < 0.1, r2  # r2 stands in the door
            study = Scenario("through-the-door", HOUSE.name, Pose2D(7.5, 2.0, 180.0), HOUSE.objects)  # the desk's bottle too
            result = _fetched(client, study)
            assert result.outcome == "failed", result
            assert "robot r2 of the fleet stood in the way" in result.reason, result.reason
            assert result.grasped_from is not None and result.closest_person is None, result  # grasped in the study; no person
            assert result.people_regroundings == 0, result
            hall = Scenario("outside-the-study", HOUSE.name, HALL, HOUSE.objects)
            searched = _fetched(client, hall)
            assert searched.outcome == "failed", searched
            named = re.search(r"robot r2 of the fleet, standing at \(([-\d.]+), ([-\d.]+)\), kept the base from (\d+) of the \d+ scan poses "
                              r"of Desk1 .* not reported missing", searched.reason)
            assert named and math.dist((float(named[1]), float(named[2])), (r2.x, r2.y)) < 0.1 and int(named[3]) >= 1, searched.reason
            assert searched.replans == 0 and searched.found_from is None, searched
            believed = client.call("kb", "location_of", LocationRequest("Bottle1"), ObjectInfo, timeout=30)
            assert believed.status == "on_workspace" and believed.parent == "Desk1", believed
    finally:
        stop_process(up, timeout=60)


def _fetched(client: Client, scenario: Scenario) -> FetchResult:
    """r1's fetch of the desk's bottle from `scenario`'s start, to its end (r2 stays where it stands)."""
    task = client.call("coordinator/r1", "start", StartRequest("Bottle1", inline=scenario), StartReply).task_id
    status = until(lambda: (s := client.call("coordinator/r1", "status", TaskRequest(task), TaskStatus, timeout=30)).result and s,
                   600, "r1's fetch to end")
    assert status.result is not None
    return status.result
