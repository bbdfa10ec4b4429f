"""Several robots on one server: each robot's own services carry its name in their keys (srs/v1/sim/<robot>/...,
srs/v1/coordinator/<robot>/...), every host its own router meshed with the server's, and each robot's
coordinator drives its own simulator only; one robot's reset keeps the others' state, a task without --robot goes
to the robot that would finish it first (its queue counted), and robots ground out of each other's regions and
bodies (the KB told where each stands after its drives)."""

from __future__ import annotations

import math
import subprocess
import sys
import time

import pytest
import shapely

from shared.environment import GraspableObject, Scenario, load_environment
from shared.fleet_margin import margin
from shared.geometry import Outline, Point2
from shared.hand_over import HAND_OVER_RADIUS
from shared.launcher.registry import DEFAULT_REGISTRY, load_registry
from shared.messages.coordinator import FetchResult, StartReply, StartRequest, TaskRequest, TaskStatus
from shared.messages.kb import Reserve, RobotsReply, RobotsRequest, RobotState, Stands, UpdateReply, UpdateRequest
from shared.messages.sim import NavigateReply, NavigateRequest, RegionGoal, SimState, StateRequest
from shared.outlines import outlines_region
from shared.profile import load_profile
from shared.recording.traffic import link_traffic
from shared.replay.log_reader import read
from shared.rpc import Client, RemoteError
from shared.testing import free_port, rpc_client, stop_process, until
from tests.netns import spawn
from tests.test_two_hosts import wait_for

ROBOTS = ("r1", "r2")
MARGIN_M = margin(load_profile("cob3"), load_profile("cob3"))
"""What the fetches' groundings (the cob3 profile) keep from another robot's region."""
PATIENCE_S = 5.0
"""How long r1 waits for a region the test holds for r2 (and never moves) before taking the compromise."""
SERVER_SIDE = {s.name for s in load_registry(DEFAULT_REGISTRY) if s.host == "server"} | {"recorder"}


def _srs(*argv: str) -> list[str]:
    return [sys.executable, "-m", "shared.cli", *argv]


def _alive(endpoint: str) -> set[str]:
    import json

    out = subprocess.run(_srs("status", "--json", "--connect", endpoint), capture_output=True, text=True, timeout=60)
    return set(json.loads(out.stdout)["alive"]) if out.stdout.strip().startswith("{") else set()


def _a_robot_with_a_queue_is_passed_over(server: str, r1: str, milk: GraspableObject) -> None:
    """r1 next to the milk but busy (a paused task, another queued behind it): the task goes to r2, parked."""
    with rpc_client(r1) as client:
        near = client.call("sim/r1", "navigate", NavigateRequest(region=RegionGoal(Point2.of(
            shapely.Point(milk.x, milk.y).buffer(1.0).exterior.coords[:-1]))), NavigateReply, timeout=120).pose
        there = StartRequest("MilkBox0", inline=Scenario("near-milk", "ipa-kitchen", near, load_environment("ipa-kitchen").objects))
        busy = client.call("coordinator/r1", "start", there, StartReply).task_id
        client.call("coordinator/r1", "pause", TaskRequest(busy), TaskStatus)
        waiting = client.call("coordinator/r1", "start", there, StartReply)
        assert waiting.queue_position == 1
        try:
            chosen = subprocess.run(_srs("fetch", "MilkBox0", "--env", "ipa-kitchen", "--connect", server),
                                    capture_output=True, text=True, timeout=300)
            assert chosen.returncode == 0 and "giving the task to robot r2" in chosen.stdout, chosen.stdout[-2000:]
        finally:
            for task in (waiting.task_id, busy):
                client.call("coordinator/r1", "cancel", TaskRequest(task), TaskStatus, timeout=30)


def _fetched(client: Client, robot: str, **start: float) -> FetchResult:
    """A fetch of the kitchen's milk by `robot`, over RPC, to its end."""
    return _fetch(client, robot, **start).result


def _fetch(client: Client, robot: str, **start: float) -> TaskStatus:
    """As `_fetched`, the task's status at its end (its steps)."""
    task = client.call(f"coordinator/{robot}", "start", StartRequest("MilkBox0", env="ipa-kitchen", **start), StartReply).task_id
    status = until(lambda: (s := client.call(f"coordinator/{robot}", "status", TaskRequest(task), TaskStatus, timeout=10)).result and s,
                   300, f"{robot}'s fetch")
    assert status.result is not None
    return status


def _robots_ground_out_of_each_others_regions(server: str) -> None:
    """r2 heading for the region r1 grounded: r1 grounds elsewhere, keeping the margin; the KB refuses a third robot
    that region; each task releases its own region at its end. r2's region, held by the test, never moves: r1 waits
    its patience (the start's, short here; the coordinator's is 120 s) for it, then takes the compromise."""
    with rpc_client(server) as client:
        first = _fetched(client, "r1").groundings[0].region
        assert _robot(client, "r1").reserved == []  # released at the task's end
        client.call("kb", "update", UpdateRequest(Reserve(first.outlines(), MARGIN_M), "r2"), UpdateReply)
        with pytest.raises(RemoteError) as taken:
            client.call("kb", "update", UpdateRequest(Reserve(first.outlines(), MARGIN_M), "r3"), UpdateReply)
        assert taken.value.code == "unavailable" and "r2" in taken.value.message
        crowded = _fetch(client, "r1", crowd_patience_s=PATIENCE_S)
        second = crowded.result
        assert second is not None and second.groundings, second and second.reason
        waits = [s.detail for s in crowded.steps if s.call == "fleet.wait"]
        assert any(w.startswith(f"waited {PATIENCE_S:.0f} s: robots r2 left only a compromise") and w.endswith("took it at the patience's end")
                   for w in waits), waits
        r2s = outlines_region(first.outlines())
        for g in second.groundings:
            mine = outlines_region(g.region.outlines())
            assert mine.distance(r2s) >= MARGIN_M, (mine.distance(r2s), g.bounded_by)
        assert _robot(client, "r2").reserved == first.outlines()  # r1's resets kept r2's reservation
        client.call("kb", "update", UpdateRequest(Reserve([]), "r2"), UpdateReply)


def _parked(state: RobotState) -> bool:
    """The robot delivered and parked: back home (its coordinator parks it), holding nothing and heading for nowhere."""
    return state.at == "home" and not (state.holding or state.tray or state.reserved)


def _a_robot_standing_still_is_an_obstacle(server: str) -> None:
    """r2 told the KB it stands in the middle of the region r1 grounded: r1's next groundings keep the margin from
    r2's base centre."""
    with rpc_client(server) as client:
        first = _fetched(client, "r1").groundings[0].region
        mid = outlines_region(first.outlines()).point_on_surface()
        client.call("kb", "update", UpdateRequest(Stands(mid.x, mid.y), "r2"), UpdateReply)
        second = _fetched(client, "r1")
        assert second.groundings, second.reason
        for g in second.groundings:
            mine = outlines_region(g.region.outlines())
            assert mine.distance(mid) >= MARGIN_M - 0.02, (mine.distance(mid), g.bounded_by)


def _a_robot_waits_for_room_round_the_user_to_hand_over_in(server: str) -> None:
    """r2 holds the spot at the user's place, its margin over the whole hand-over room: r1, come to hand over, waits
    in CLAIM_ROOM with nothing of the room reserved; once r2 lets it go, r1 reserves a part of the room, drives in,
    narrows its reservation to the spot it stands on, delivers and lets that go too."""
    user = load_environment("ipa-kitchen").place("order")
    room = shapely.Point(user.x, user.y).buffer(HAND_OVER_RADIUS + 0.01)
    x, y = user.x, user.y
    spot = Outline(Point2.of(shapely.Point(x, y).buffer(0.1, quad_segs=2).exterior.coords[:-1]))
    with rpc_client(server) as client:
        client.call("kb", "update", UpdateRequest(Stands(x, y), "r2"), UpdateReply)
        client.call("kb", "update", UpdateRequest(Reserve([spot], MARGIN_M), "r2"), UpdateReply)
        task = client.call("coordinator/r1", "start", StartRequest("MilkBox0", env="ipa-kitchen"), StartReply).task_id
        status = lambda: client.call("coordinator/r1", "status", TaskRequest(task), TaskStatus, timeout=10)
        waiting = until(lambda: s if ((s := status()).result is not None or "CLAIM_ROOM" in s.active) else None, 200,
                        "r1 asking for room round the user")
        assert waiting.result is None, waiting.result and waiting.result.reason  # it did not end before the hand-over
        time.sleep(3.0)
        assert "CLAIM_ROOM" in status().active and status().result is None  # still waiting for r2's spot
        assert not _region(_robot(client, "r1")).within(room)
        client.call("kb", "update", UpdateRequest(Reserve([]), "r2"), UpdateReply)
        done = until(lambda: (s := status()).result and s, 120, "r1's fetch")
    assert done.result.outcome == "succeeded", done.result.reason
    # r1 reserved part of the room once r2 let it go (its journal says so: the reservation itself lasts only until
    # r1 stands in it, too short for polling the KB to catch on an unpaced simulator)
    claimed = next(s for s in done.steps if s.detail.startswith("reserve room round "))
    assert claimed.ok and float(claimed.detail.rsplit("after ", 1)[1].split(" s")[0]) >= 3.0, claimed
    handed_over_then_released(done)


def handed_over_then_released(status: TaskStatus) -> None:
    """The fleet robot's task narrowed its reservation to the spot it stood on once arrived by the user, handed over,
    then let that spot go and reserved its parking place before driving there (a robot parking holds nothing by the
    user, and the others know it is on its way)."""
    steps = status.steps
    spot = next(s.index for s in steps if s.detail.startswith("reserve only the spot"))
    handed = next(s.index for s in steps if s.call == "sim.deliver")
    released = next(s.index for s in steps if s.detail == "reserve nothing: handed over")
    heading = next(s.index for s in steps if s.detail.startswith("reserve only the parking place"))
    parked = next(s.index for s in steps if s.detail.startswith("park at"))
    assert spot < handed < released < heading < parked, steps
    assert all(s.ok for s in steps if s.index in (spot, released, heading)), steps


def _region(state: RobotState) -> shapely.Geometry:
    return outlines_region(state.reserved)


def _robot(client: Client, name: str) -> RobotState:
    return next(r for r in client.call("kb", "robots", RobotsRequest(), RobotsReply, timeout=30).robots if r.name == name)


@pytest.mark.timeout(600)  # nine fetches on a shared machine
def test_two_robots_on_one_server_each_drive_their_own_sim(tmp_path):
    server = f"tcp/127.0.0.1:{free_port()}"
    robots = {r: f"tcp/127.0.0.1:{free_port()}" for r in ROBOTS}
    procs = [spawn(_srs("up", "--role", "server", "--listen", server, "--data-root", str(tmp_path / "server")),
                   tmp_path / "server.out")]
    procs += [spawn(_srs("up", "--role", "robot", "--robot", r, "--listen", ep, "--peer-router", server,
                         "--data-root", str(tmp_path / r)), tmp_path / f"{r}.out") for r, ep in robots.items()]
    try:
        wanted = SERVER_SIDE | {f"{s}/{r}" for s in ("sim", "coordinator") for r in ROBOTS}
        assert wait_for(lambda: _alive(server) >= wanted, 180, "both robots' services seen from the server")
        assert "sim" not in _alive(server), "no robot answers for the unnamed sim"
        for r, ep in robots.items():
            done = subprocess.run(_srs("fetch", "MilkBox0", "--env", "ipa-kitchen", "--robot", r, "--connect", ep),
                                  capture_output=True, text=True, timeout=300)
            assert done.returncode == 0, done.stdout[-2000:]
            with rpc_client(server) as client:  # the KB heard the robot's own feedback: where it went, what it holds
                known = {k.name: k for k in client.call("kb", "robots", RobotsRequest(), RobotsReply, timeout=30).robots}
                there = client.call(f"sim/{r}", "state", StateRequest(), SimState, timeout=30).pose
            assert known[r].stands is not None and math.dist((known[r].stands.x, known[r].stands.y), (there.x, there.y)) < 0.1
            assert _parked(known[r]) and known["COB3"].at == "home"  # the fetch's --env reset the rest
            assert all(_parked(known[o]) and known[o].stands for o in ROBOTS[:ROBOTS.index(r)])  # but kept the other robots
        milk = next(o for o in load_environment("ipa-kitchen").objects if o.name == "MilkBox0")
        with rpc_client(robots["r2"]) as client:  # r2 goes next to the milk: without --robot the task is r2's
            near = client.call("sim/r2", "navigate", NavigateRequest(region=RegionGoal(Point2.of(
                shapely.Point(milk.x, milk.y).buffer(1.0).exterior.coords[:-1]))), NavigateReply, timeout=120)
        assert math.dist((near.pose.x, near.pose.y), (milk.x, milk.y)) < 1.1
        chosen = subprocess.run(_srs("fetch", "MilkBox0", "--env", "ipa-kitchen", "--connect", server),
                                capture_output=True, text=True, timeout=300)
        assert chosen.returncode == 0 and "giving the task to robot r2" in chosen.stdout, chosen.stdout[-2000:]
        refused = subprocess.run(_srs("fetch", "MilkBox0", "--env", "ipa-kitchen", "--robot", "r3", "--connect", server),
                                 capture_output=True, text=True, timeout=60)
        assert refused.returncode != 0 and "coordinator/r3" in refused.stderr + refused.stdout
        _a_robot_with_a_queue_is_passed_over(server, robots["r1"], milk)
        _robots_ground_out_of_each_others_regions(server)
        _a_robot_standing_still_is_an_obstacle(server)
        _a_robot_waits_for_room_round_the_user_to_hand_over_in(server)
        time.sleep(1.0)  # the last records reach the recorder
    finally:
        for p in reversed(procs):
            stop_process(p, timeout=30)
    log = next((tmp_path / "server" / "logs").glob("srs-*.mcap"))
    pairs = {(e["caller"], e["callee"]) for m in read(log) if m.is_exchange for e in [m.exchange()]}
    for r in ROBOTS:
        assert (f"coordinator/{r}", f"sim/{r}") in pairs and (f"coordinator/{r}", "grounding-grasp") in pairs
    assert not {("coordinator/r1", "sim/r2"), ("coordinator/r2", "sim/r1")} & pairs
    calls = link_traffic(log, load_registry(DEFAULT_REGISTRY))["calls"]
    assert "sim/r1/navigate" not in calls and calls["planner/plan"]["calls"] == 9  # robot-local stays local; a plan per fetch
