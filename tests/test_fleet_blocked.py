"""A fleet robot standing still in the only way: on `srs up --robots r1,r2` (one sim process, one world) r2 stands
in the study door while r1, in the study, fetches the desk's bottle; r1's coordinator grasps it, drives towards the
user up to r2, waits its patience there (no way round, and r2, not driving, has no right of way to make way for:
the hand-over drive's 120 s, sim time, unpaced) and fails the task naming the robot (outcome "blocked_by_robot"), not
a person; nothing is grounded again round people."""

from __future__ import annotations

import math

from shared.environment import Scenario, load_environment
from shared.geometry import Pose2D
from shared.messages.coordinator import StartReply, StartRequest, TaskRequest, TaskStatus
from shared.messages.sim import ResetReply, ResetRequest
from shared.testing import free_port, rpc_client, stop_process, until
from tests.netns import spawn
from tests.test_fleet import SERVER_SIDE, _alive, _srs

HOUSE = load_environment("salford-house")
DOOR = Pose2D(6.0, 2.0, 0.0)
"""The study door of salford-house (1.2 m between the walls at x = 6): a standing base there leaves no way by."""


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
            task = client.call("coordinator/r1", "start", StartRequest("Bottle1", inline=study), StartReply).task_id
            status = until(lambda: (s := client.call("coordinator/r1", "status", TaskRequest(task), TaskStatus, timeout=30)).result and s,
                           600, "r1's fetch to end")
        result = status.result
        assert result.outcome == "failed", result
        assert "robot r2 of the fleet stood in the way" in result.reason, result.reason
        assert result.grasped_from is not None and result.closest_person is None, result  # grasped in the study; no person
        assert result.people_regroundings == 0, result
    finally:
        stop_process(up, timeout=60)
