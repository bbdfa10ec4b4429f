"""Several robots on one server: each robot's own services carry its name in their keys (srs/v1/sim/<robot>/...,
srs/v1/coordinator/<robot>/...), every host its own router meshed with the server's, and each robot's
coordinator drives its own simulator only."""

from __future__ import annotations

import math
import subprocess
import sys
import time

import shapely

from shared.environment import load_environment
from shared.geometry import Point2
from shared.launcher.registry import DEFAULT_REGISTRY, load_registry
from shared.messages.kb import RobotsReply, RobotsRequest, RobotState
from shared.messages.sim import NavigateReply, NavigateRequest, RegionGoal
from shared.recording.traffic import link_traffic
from shared.replay.log_reader import read
from shared.testing import free_port, rpc_client, stop_process
from tests.netns import spawn
from tests.test_two_hosts import wait_for

ROBOTS = ("r1", "r2")
SERVER_SIDE = {s.name for s in load_registry(DEFAULT_REGISTRY) if s.host == "server"} | {"recorder"}


def _srs(*argv: str) -> list[str]:
    return [sys.executable, "-m", "shared.cli", *argv]


def _alive(endpoint: str) -> set[str]:
    import json

    out = subprocess.run(_srs("status", "--json", "--connect", endpoint), capture_output=True, text=True, timeout=60)
    return set(json.loads(out.stdout)["alive"]) if out.stdout.strip().startswith("{") else set()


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
            assert known[r] == RobotState(r, "order") and known["COB3"].at == "home"  # the fetch's --env reset the rest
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
    assert "sim/r1/navigate" not in calls and calls["planner/plan"]["calls"] == 3  # robot-local stays local
