"""Several robots in one live world: `srs up --robots r1,r2` runs one sim process serving both robots' bodies in
one PyBullet world (srs/v1/sim/r1/..., srs/v1/sim/r2/...) and a coordinator per robot; both fetch at once, each
driven by its own coordinator, and their bodies never come within the near-miss distance of each other.

The sim drives over wall time (pace), so a robot that waits for another really lets it move meanwhile; a robot
that has handed over is sent to park (as an operator would: the coordinator does not park it), since the second
can hand over only once the first has left the user's side."""

from __future__ import annotations

import math
import subprocess
import threading
import time

import msgspec

from services.sim.fleet import NEAR_MISS
from services.sim.robot import BASE_RADIUS
from shared.geometry import Pose2D
from shared.launcher.registry import DEFAULT_REGISTRY
from shared.messages.sim import NavigateReply, NavigateRequest, SimState
from shared.replay.log_reader import read
from shared.testing import free_port, rpc_client, stop_process
from shared.testing import until as wait_for
from shared.zconfig import open_client
from tests.netns import spawn
from tests.test_fleet import SERVER_SIDE, _alive, _srs

ROBOTS = ("r1", "r2")
FETCHES = {"r1": "MilkBox1", "r2": "Cup1"}  # salford-house: the kitchen table and the counter beside it
PARK = {"r1": Pose2D(5.0, 1.75, 0.0), "r2": Pose2D(7.0, 2.0, 0.0)}  # in the corridor by the charging place
PACE = 5.0
def _gap(state: SimState) -> float:
    """The gap (edge to edge) between the two robots' bodies in one world state."""
    a, b = (r.pose for r in state.robots)
    return math.dist((a.x, a.y), (b.x, b.y)) - 2 * BASE_RADIUS


def test_two_robots_in_one_live_world_fetch_at_once_and_keep_clear(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    registry = tmp_path / "services.toml"  # the product's services, the sim driving at PACE times real time
    registry.write_text(DEFAULT_REGISTRY.read_text().replace("one_for_fleet = true\n", f"one_for_fleet = true\noptions = {{ pace = {PACE} }}\n"))
    up = spawn(_srs("up", "--robots", ",".join(ROBOTS), "--listen", endpoint, "--data-root", str(tmp_path), "--registry", str(registry)),
               tmp_path / "up.out")
    states: dict[str, list[SimState]] = {r: [] for r in ROBOTS}
    lock = threading.Lock()
    decode = msgspec.json.Decoder(SimState).decode

    def on_state(sample) -> None:
        robot = str(sample.key_expr).split("/")[3]
        with lock:
            states[robot].append(decode(sample.payload.to_bytes()))

    done: dict[str, tuple[int, str]] = {}

    def fetch_then_park(robot: str) -> None:
        fetch = subprocess.run(_srs("fetch", FETCHES[robot], "--env", "salford-house", "--robot", robot, "--connect", endpoint),
                               capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=600)
        with rpc_client(endpoint) as client:
            client.call(f"sim/{robot}", "navigate", NavigateRequest(pose=PARK[robot]), NavigateReply, timeout=300)
        done[robot] = (fetch.returncode, fetch.stdout + fetch.stderr)

    session = None
    try:
        wanted = SERVER_SIDE | {f"{s}/{r}" for s in ("sim", "coordinator") for r in ROBOTS}
        wait_for(lambda: _alive(endpoint) >= wanted, 180, "both robots' services")
        assert "sim" not in _alive(endpoint)
        launcher = subprocess.run(_srs("status", "--json", "--connect", endpoint), capture_output=True, text=True, timeout=60)
        sims = [p for p in msgspec.json.decode(launcher.stdout)["launcher"]["processes"] if p["name"].startswith("sim")]
        assert [p["name"] for p in sims] == ["sim/r1+r2"]  # one process, one world, for both
        session = open_client(endpoint)
        subscriber = session.declare_subscriber("srs/v1/sim/*/world", on_state)
        robots = [threading.Thread(target=fetch_then_park, args=(r,)) for r in ROBOTS]  # at once: each robot's
        for t in robots:  # coordinator drives its own body
            t.start()
        for t in robots:
            t.join(900)
        for r in ROBOTS:
            code, out = done[r]
            assert code == 0, f"{r}: {out[-3000:]}"
        time.sleep(1.0)  # the last states and records arrive
        subscriber.undeclare()
    finally:
        if session is not None:
            session.close()
        stop_process(up, timeout=30)
    with lock:
        both = [s for r in ROBOTS for s in states[r]]
    for r in ROBOTS:
        assert states[r] and all({x.name for x in s.robots} == set(ROBOTS) for s in states[r])  # every body in the stream
        last = states[r][-1]
        assert FETCHES[r] not in last.tray and last.holding is None  # handed over
    assert min(_gap(s) for s in both) >= NEAR_MISS
    closest = min(s.closest_robot for s in both if s.closest_robot is not None)  # the sim's own: every step of every drive
    assert closest >= NEAR_MISS, closest
    moves = {r: {(round(s.pose.x, 2), round(s.pose.y, 2)) for s in states[r]} for r in ROBOTS}
    assert all(len(m) > 3 for m in moves.values())  # both drove about
    log = next((tmp_path / "logs").glob("srs-*.mcap"))
    pairs = {(e["caller"], e["callee"]) for m in read(log) if m.is_exchange for e in [m.exchange()]}
    assert {("coordinator/r1", "sim/r1"), ("coordinator/r2", "sim/r2")} <= pairs
    assert not {("coordinator/r1", "sim/r2"), ("coordinator/r2", "sim/r1")} & pairs
