"""The sim served for two robots by one real process (`srs serve sim --robots r1,r2`, one world) on loopback, unpaced:
a drive's first way knows the other robot's timed plan (two robots whose ways cross in the study door both arrive,
the second waiting at its start for the first to pass rather than meeting it in the door), and while r1 drives
unpaced, r2's calls are answered at the world's one clock."""

from __future__ import annotations

import contextlib
import math
import subprocess
import sys
import threading
from collections.abc import Iterator

from services.sim.fleet import NEAR_MISS
from services.sim.navigation import NavMap
from services.sim.robot import BASE_RADIUS
from services.sim.timing import TimeModel
from shared.environment import Scenario, load_environment
from shared.geometry import Pose2D
from shared.liveliness import wait_alive
from shared.messages import sim as m
from shared.rpc import Client
from shared.testing import rpc_client, running_router, stop_process, until

HOUSE = load_environment("salford-house")
LIVING = Pose2D(3.3, 4.7, 0.0)
"""By the kitchen table of salford-house, above the hall; the study door (1.2 m wide at x = 6, y 1.4-2.6) is down
the hall on its left."""
IN_STUDY = Pose2D(8.8, 1.5, 180.0)
PACE = 10.0
"""Sim seconds per wall second of the drives through the door: r2's call comes while r1 is still on its way there,
however loaded the machine (unpaced, r1's whole drive takes a fraction of a wall second)."""
TIMEOUT_S = 120.0
"""Bound on one call on a loaded machine (a drive of about a minute of sim time takes a few wall seconds)."""


@contextlib.contextmanager
def served(pace: float) -> Iterator[Client]:
    """One sim process serving r1 and r2 in one world at `pace`, the robots reset: r1 by the kitchen table, r2 in the
    study."""
    with running_router() as endpoint:
        proc = subprocess.Popen([sys.executable, "-m", "shared.cli", "serve", "sim", "--robots", "r1,r2", "--connect", endpoint,
                                 "--option", f"pace={pace}"], start_new_session=True, stdin=subprocess.DEVNULL)
        try:
            with rpc_client(endpoint) as client:
                wait_alive(endpoint, "sim/r2", 120)
                client.call("sim/r1", "reset", m.ResetRequest(inline=Scenario("door", HOUSE.name, LIVING, [])), m.ResetReply, timeout=TIMEOUT_S)
                assert _go(client, "r2", IN_STUDY).outcome == "arrived"
                yield client
        finally:
            stop_process(proc, timeout=30)


def _go(client: Client, robot: str, pose: Pose2D) -> m.NavigateReply:
    return client.call(f"sim/{robot}", "navigate", m.NavigateRequest(pose=pose), m.NavigateReply, timeout=TIMEOUT_S)


def _state(client: Client, robot: str) -> m.SimState:
    return client.call(f"sim/{robot}", "state", m.StateRequest(), m.SimState, timeout=TIMEOUT_S)


def _under_way(client: Client, robot: str, goal: Pose2D) -> tuple[threading.Thread, dict]:
    """`robot`'s drive to `goal` in a thread, returned once its clock has moved on (the drive is under way)."""
    t0 = _state(client, robot).sim_time
    reply: dict = {}
    drive = threading.Thread(target=lambda: reply.update(r=_go(client, robot, goal)))
    drive.start()
    other = "r2" if robot == "r1" else "r1"
    until(lambda: _state(client, other).sim_time > t0 + 0.5 or not drive.is_alive(), TIMEOUT_S, f"{robot}'s drive under way", every=0.01)
    return drive, reply


def test_two_robots_whose_first_ways_cross_in_the_door_both_arrive_and_never_come_near():
    with served(PACE) as client:
        _cross_in_the_door(client)


def _cross_in_the_door(served: Client) -> None:
    r1_goal, r2_goal = Pose2D(8.5, 3.0, 0.0), Pose2D(5.0, 0.9, 180.0)  # r1 into the study, r2 out: both through the door
    r2_from = _state(served, "r2").pose
    alone = NavMap(HOUSE, BASE_RADIUS).to_pose((r2_from.x, r2_from.y), (r2_goal.x, r2_goal.y)).length
    drive, r1 = _under_way(served, "r1", r1_goal)
    r2 = _go(served, "r2", r2_goal)  # committed while r1 is on its way to the door
    drive.join(TIMEOUT_S)
    assert r1["r"].outcome == "arrived" and r2.outcome == "arrived", (r1, r2)
    assert min(r1["r"].closest_robot, r2.closest_robot) >= NEAR_MISS, (r1, r2)
    assert _state(served, "r1").closest_robot >= NEAR_MISS
    assert r2.length < alone + 0.1, (r2.length, alone)  # its first way was the door's, never off it to make way
    assert r2.duration_s > TimeModel().travel(alone, 0.0, True) + 2.0, r2  # it stood at its start to let r1 by first


def test_a_call_on_r2_is_answered_while_r1_drives_unpaced_at_the_worlds_clock():
    with served(0.0) as client:
        _answered_meanwhile(client)


def _answered_meanwhile(served: Client) -> None:
    start = _state(served, "r1")
    goal = Pose2D(8.0, 5.2, 0.0)  # the living room, by the TV: metres away from the kitchen table
    drive, reply = _under_way(served, "r1", goal)
    seen = []
    while drive.is_alive():
        state = _state(served, "r2")
        if drive.is_alive():
            r1 = next(r.pose for r in state.robots if r.name == "r1")
            seen.append((state.sim_time, r1))
    drive.join(TIMEOUT_S)
    done = reply["r"]
    assert done.outcome == "arrived", done
    mid = [(t, p) for t, p in seen if math.dist((p.x, p.y), (start.pose.x, start.pose.y)) > 0.2 and math.dist((p.x, p.y), (goal.x, goal.y)) > 0.2]
    assert mid, seen  # r2 was answered with r1 on its way, neither where it set out nor at its goal
    assert start.sim_time < mid[0][0] < done.sim_time  # and r2's clock is the world's: where r1's drive had got to
