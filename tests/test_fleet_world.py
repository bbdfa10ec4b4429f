"""Several robots in one live world: `srs up --robots r1,r2` runs one sim process serving both robots' bodies in
one PyBullet world (srs/v1/sim/r1/..., srs/v1/sim/r2/...) and a coordinator per robot; both fetch at once, each
driven by its own coordinator, and their bodies never come within the near-miss distance of each other.

The sim drives over wall time (pace), so a robot that waits for another really lets it move meanwhile; each
coordinator parks its robot once it has handed over (nothing else queued), so the second reaches the user once the
first has left. People are the world's: a person started through r1's keys is on r2's way and in r2's sensing.
Every wait is for a condition, with bounds generous enough for a loaded machine."""

from __future__ import annotations

import math
import subprocess
import threading
from pathlib import Path

import msgspec

from services.sim.fleet import NEAR_MISS
from services.sim.robot import BASE_RADIUS
from shared.environment import load_environment
from shared.geometry import Point2
from shared.launcher.registry import DEFAULT_REGISTRY
from shared.messages.sim import (
    HumanReply,
    HumanWalkReply,
    HumanWalkRequest,
    NavigateReply,
    NavigateRequest,
    SenseHumanRequest,
    SimState,
    StateRequest,
)
from shared.replay.log_reader import read
from shared.rpc import Client
from shared.testing import free_port, rpc_client, stop_process
from shared.testing import until as wait_for
from shared.zconfig import open_client
from tests.netns import spawn
from tests.test_fleet import SERVER_SIDE, _alive, _srs

ROBOTS = ("r1", "r2")
FETCHES = {"r1": "MilkBox1", "r2": "Cup1"}  # salford-house: the kitchen table and the counter beside it
USER = load_environment("salford-house").place("order")
PACE = 5.0
FETCH_TIMEOUT_S = 900.0
"""Bounds for a loaded machine (2 shared cores, several people's work): the fetches take 1-3 minutes unloaded."""


def _gap(state: SimState) -> float:
    """The gap (edge to edge) between the two robots' bodies in one world state."""
    a, b = (r.pose for r in state.robots)
    return math.dist((a.x, a.y), (b.x, b.y)) - 2 * BASE_RADIUS


def _state(client: Client, robot: str) -> SimState:
    return client.call(f"sim/{robot}", "state", StateRequest(), SimState, timeout=60)


def paced_fleet(tmp_path: Path, endpoint: str, pace: float = PACE) -> subprocess.Popen:
    """`srs up --robots r1,r2` listening on `endpoint`, its one sim driving at `pace` times real time."""
    registry = tmp_path / "services.toml"  # the product's services, the sim paced
    registry.write_text(DEFAULT_REGISTRY.read_text().replace("one_for_fleet = true\n", f"one_for_fleet = true\noptions = {{ pace = {pace} }}\n"))
    return spawn(_srs("up", "--robots", ",".join(ROBOTS), "--listen", endpoint, "--data-root", str(tmp_path), "--registry", str(registry)),
                 tmp_path / "up.out")


def test_two_robots_in_one_live_world_fetch_at_once_park_and_share_people(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = paced_fleet(tmp_path, endpoint)
    states: dict[str, list[SimState]] = {r: [] for r in ROBOTS}
    lock = threading.Lock()
    decode = msgspec.json.Decoder(SimState).decode

    def on_state(sample) -> None:
        robot = str(sample.key_expr).split("/")[3]
        with lock:
            states[robot].append(decode(sample.payload.to_bytes()))

    done: dict[str, tuple[int, str]] = {}

    def fetch(robot: str) -> None:
        run = subprocess.run(_srs("fetch", FETCHES[robot], "--env", "salford-house", "--robot", robot, "--connect", endpoint),
                             capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=FETCH_TIMEOUT_S)
        done[robot] = (run.returncode, run.stdout + run.stderr)

    session = None
    try:
        wanted = SERVER_SIDE | {f"{s}/{r}" for s in ("sim", "coordinator") for r in ROBOTS}
        wait_for(lambda: _alive(endpoint) >= wanted, 300, "both robots' services", every=1.0)
        assert "sim" not in _alive(endpoint)
        launcher = subprocess.run(_srs("status", "--json", "--connect", endpoint), capture_output=True, text=True, timeout=120)
        sims = [p for p in msgspec.json.decode(launcher.stdout)["launcher"]["processes"] if p["name"].startswith("sim")]
        assert [p["name"] for p in sims] == ["sim/r1+r2"]  # one process, one world, for both
        session = open_client(endpoint)
        subscriber = session.declare_subscriber("srs/v1/sim/*/world", on_state)
        robots = [threading.Thread(target=fetch, args=(r,)) for r in ROBOTS]  # at once: each robot's
        for t in robots:  # coordinator drives its own body, and parks it
            t.start()
        for t in robots:
            t.join(FETCH_TIMEOUT_S + 60)
        for r in ROBOTS:
            code, out = done[r]
            assert code == 0, f"{r}: {out[-3000:]}"
        with rpc_client(endpoint) as client:
            parked = {r: _state(client, r) for r in ROBOTS}
            for r, state in parked.items():  # handed over and left the user's side for its parking place
                assert FETCHES[r] not in state.tray and state.holding is None
                assert math.dist((state.pose.x, state.pose.y), (USER.x, USER.y)) > 1.5, (r, state.pose)
            wait_for(lambda: all(states[r] and states[r][-1].pose == parked[r].pose for r in ROBOTS), 60, "the parked states streamed")
            people_are_the_worlds(client, parked["r2"])
        subscriber.undeclare()
    finally:
        if session is not None:
            session.close()
        stop_process(up, timeout=60)
    with lock:
        both = [s for r in ROBOTS for s in states[r]]
    for r in ROBOTS:
        assert states[r] and all({x.name for x in s.robots} == set(ROBOTS) for s in states[r])  # every body in the stream
    assert min(_gap(s) for s in both) >= NEAR_MISS
    closest = min(s.closest_robot for s in both if s.closest_robot is not None)  # the sim's own: every step of every drive
    assert closest >= NEAR_MISS, closest
    moves = {r: {(round(s.pose.x, 2), round(s.pose.y, 2)) for s in states[r]} for r in ROBOTS}
    assert all(len(m) > 3 for m in moves.values())  # both drove about
    log = next((tmp_path / "logs").glob("srs-*.mcap"))
    pairs = {(e["caller"], e["callee"]) for m in read(log) if m.is_exchange for e in [m.exchange()]}
    assert {("coordinator/r1", "sim/r1"), ("coordinator/r2", "sim/r2")} <= pairs
    assert not {("coordinator/r1", "sim/r2"), ("coordinator/r2", "sim/r1")} & pairs


def people_are_the_worlds(client: Client, r2: SimState) -> None:
    """A drive of r2 among robots only counts no person; a person walk_human starts through r1's keys is in r2's
    world state and sensing (once), and r2's drive keeps its gap from them."""
    goal = NavigateRequest(pose=msgspec.structs.replace(r2.pose, x=r2.pose.x + 0.3 * (USER.x - r2.pose.x), y=r2.pose.y + 0.3 * (USER.y - r2.pose.y)))
    there = client.call("sim/r2", "navigate", goal, NavigateReply, timeout=300)
    assert there.closest_person is None and there.closest_robot is not None, there  # r1 stands near: a robot, no person
    back = NavigateRequest(pose=r2.pose)
    way = [(USER.x, USER.y), (USER.x, USER.y - 1.0)]  # the user's place, towards r2
    client.call("sim/r1", "walk_human", HumanWalkRequest(Point2.of(way), 0.3), HumanWalkReply, timeout=60)
    seen = client.call("sim/r2", "sense_human", SenseHumanRequest(), HumanReply, timeout=60)
    assert [p.name for p in seen.people] == ["person"]
    assert _state(client, "r2").human is not None and _state(client, "r1").human is not None
    drive = client.call("sim/r2", "navigate", back, NavigateReply, timeout=600)
    assert drive.outcome == "arrived" and drive.closest_person is not None, drive  # r2's navigation kept r1's person
    assert drive.closest_person >= 0.5 - 1e-6, drive  # in view, at its clearance at least
