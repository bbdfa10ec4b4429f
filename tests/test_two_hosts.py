"""A robot and a server on two network stacks (namespaces joined by a veth pair), each with its own router, the
routers connected router to router: the fetch task end to end across them, the link cut for 5 s mid-task, and
the system answering again when it is back, without restarts; the server's recorder logs the robot's exchanges.
The same two hosts under the secure profile: TLS with mutual authentication between the routers and for every
client, the fetch across them, and a client without a certificate refused across the link."""

from __future__ import annotations

import json
import re
import subprocess
import time
from pathlib import Path

from shared.launcher.registry import DEFAULT_REGISTRY, load_registry
from shared.recording.traffic import link_traffic
from shared.replay.log_reader import read
from shared.testing import stop_process
from shared.testing import until as wait_for
from tests.netns import Host, spawn, two_hosts

PORT = 7447
CUT_S = 5.0
EVERY = {s.name for s in load_registry(DEFAULT_REGISTRY)}
FETCH = ("fetch", "MilkBox0", "--env", "ipa-kitchen")


def paced_registry(path: Path, pace: float) -> Path:
    """The product's registry with the simulator paced in wall time, so a task lasts long enough to cut it."""
    text = DEFAULT_REGISTRY.read_text()
    sim = 'target = "services.sim.service:build"\n'
    assert sim in text
    path.write_text(text.replace(sim, f'{sim}[service.options]\npace = "{pace}"\n'))
    return path


def status(host: Host, timeout: float = 60.0, secure: Path | None = None) -> dict:
    """`srs status --json` run on `host` against its own router ({} while its router is not listening), as the
    operator of the secure profile in `secure` if given."""
    profile = ("--secure", str(secure)) if secure is not None else ()
    out = subprocess.run(host.srs(*profile, "status", "--json", "--connect", f"tcp/{host.address}:{PORT}"),
                         capture_output=True, text=True, timeout=timeout)
    return json.loads(out.stdout) if out.stdout.strip().startswith("{") else {}


def pids(report: dict) -> dict[str, tuple[int, int]]:
    """Every process of every launcher (one per host), by name, with its pid and restarts."""
    return {p["name"]: (p["pid"], p["restarts"]) for one in report["launchers"] for p in one["processes"]}


def host_of(report: dict) -> dict[str, set[str]]:
    """The processes of each launcher, by the endpoint it listens on."""
    return {one["endpoint"]: {p["name"] for p in one["processes"]} for one in report["launchers"]}


def test_robot_and_server_on_two_hosts_ride_out_a_cut_link(tmp_path):
    registry = paced_registry(tmp_path / "services.toml", 4.0)
    with two_hosts() as (server, robot):
        up = [spawn(server.srs("up", "--role", "server", "--insecure", "--listen", f"tcp/{server.address}:{PORT}",
                               "--registry", str(registry), "--data-root", str(tmp_path / "server")), tmp_path / "server.out"),
              spawn(robot.srs("up", "--role", "robot", "--insecure", "--listen", f"tcp/{robot.address}:{PORT}",
                              "--peer-router", f"tcp/{server.address}:{PORT}", "--registry", str(registry),
                              "--data-root", str(tmp_path / "robot")), tmp_path / "robot.out")]
        try:
            seen = wait_for(lambda: (s := status(robot)) and set(s["alive"]) >= EVERY and s, 180, "every service seen from the robot")
            seen = wait_for(lambda: (s := status(robot)) and len(s["launchers"]) == 2 and s, 30, "both launchers")
            assert host_of(seen) == {f"tcp/{robot.address}:{PORT}": {"sim", "coordinator"},
                                     f"tcp/{server.address}:{PORT}": EVERY - {"sim", "coordinator"}}
            before = pids(seen)

            fetch = subprocess.Popen(robot.srs(*FETCH, "--connect", f"tcp/{robot.address}:{PORT}"),
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
            time.sleep(3.0)  # the task is under way: planned, searching
            assert fetch.poll() is None, "the task must still be running when the link goes down"
            robot.set_link(False)
            cut = time.monotonic()
            during = status(robot, timeout=30)  # answers, and says the server does not, instead of hanging
            assert time.monotonic() - cut < 20
            # a timeout, or no service once the link's lease ran out and the server's tokens went (later under load)
            assert re.search(r"did not answer|no service answers", during["health"]["kb"].get("error", "")), during["health"]["kb"]
            time.sleep(max(0.0, CUT_S - (time.monotonic() - cut)))
            robot.set_link(True)

            out, _ = fetch.communicate(timeout=240)  # no hang: the task ends, one way or the other
            if fetch.returncode != 0:  # it may fail, but then with its reason
                assert re.search(r"fetch MilkBox0: failed", out) and "reason" in out, out

            back = wait_for(lambda: (s := status(robot)) and set(s["alive"]) >= EVERY and len(s["launchers"]) == 2
                            and not any("error" in h for h in s["health"].values()) and s, 60, "the server answering again")
            assert pids(back) == before, "nothing was restarted"
            again = subprocess.run(robot.srs(*FETCH, "--connect", f"tcp/{robot.address}:{PORT}"),
                                   capture_output=True, text=True, timeout=240)
            assert again.returncode == 0, again.stdout[-2000:]
        finally:
            for p in reversed(up):
                stop_process(p, timeout=30)
    logs = list((tmp_path / "server" / "logs").glob("srs-*.mcap"))
    assert len(logs) == 1 and not list((tmp_path / "robot" / "logs").glob("srs-*.mcap")), "one recorder, on the server"
    pairs = {(e["caller"], e["callee"]) for r in read(logs[0]) if r.is_exchange for e in [r.exchange()]}
    assert ("coordinator", "sim") in pairs, "the robot's own exchanges reach the server's recorder"
    assert {("coordinator", "kb"), ("coordinator", "grounding-grasp")} <= pairs
    link = link_traffic(logs[0], load_registry(registry))
    assert link["calls"]["grounding-grasp/ground"]["reply_bytes"] > 0 and "sim/navigate" not in link["calls"]
    assert link["records"]["records"] > 0 and link["total_bytes"] > link["records"]["bytes"]


def test_robot_and_server_on_two_hosts_under_the_secure_profile(tmp_path):
    with two_hosts() as (server, robot):
        creds = tmp_path / "creds"
        subprocess.run(server.srs("secure", "init", str(creds), "--host", server.address, "--host", robot.address),
                       check=True, capture_output=True, timeout=120)
        up = [spawn(server.srs("up", "--role", "server", "--secure", str(creds), "--listen", f"tcp/{server.address}:{PORT}",
                               "--data-root", str(tmp_path / "server")), tmp_path / "server.out"),
              spawn(robot.srs("up", "--role", "robot", "--secure", str(creds), "--listen", f"tcp/{robot.address}:{PORT}",
                              "--peer-router", f"tcp/{server.address}:{PORT}", "--data-root", str(tmp_path / "robot")),
                    tmp_path / "robot.out")]
        try:
            wait_for(lambda: (s := status(robot, secure=creds)) and set(s["alive"]) >= EVERY and s, 180,
                     "every service seen from the robot over TLS")
            done = subprocess.run(robot.srs("--secure", str(creds), *FETCH, "--connect", f"tcp/{robot.address}:{PORT}"),
                                  capture_output=True, text=True, timeout=240)
            assert done.returncode == 0, done.stdout[-2000:]
            bare = subprocess.run(robot.srs("status", "--json", "--connect", f"tcp/{server.address}:{PORT}"),
                                  capture_output=True, text=True, timeout=60)  # no certificate, across the link
            assert bare.returncode != 0 and "Traceback" not in bare.stderr, bare.stdout + bare.stderr
        finally:
            for p in reversed(up):
                stop_process(p, timeout=30)
    logs = list((tmp_path / "server" / "logs").glob("srs-*.mcap"))
    pairs = {(e["caller"], e["callee"]) for r in read(logs[0]) if r.is_exchange for e in [r.exchange()]}
    assert ("coordinator", "sim") in pairs and ("coordinator", "grounding-grasp") in pairs, "the robot's records crossed over TLS"
