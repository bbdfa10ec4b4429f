"""Replicas of one service: several complete queryables on one key, callers spreading over the live ones."""

from __future__ import annotations

import os
import signal
import time
from concurrent.futures import ThreadPoolExecutor

from shared.keys import method_key
from shared.rpc.instances import Instances
from shared.testing import rpc_client, spawn_service, stop_process
from shared.tests.conftest import ECHO_REGISTRY
from shared.tests.echo_service import Echo, Sleep


def _wait_instances(instances: Instances, service: str, n: int, timeout: float = 30.0) -> set[str]:
    deadline = time.monotonic() + timeout
    while len(live := instances.live(service)) != n:
        assert time.monotonic() < deadline, f"{service}: {len(live)} live instances, expected {n}"
        time.sleep(0.05)
    return live


def test_calls_spread_over_every_live_replica_and_skip_a_killed_one(router, tmp_path):
    procs = [spawn_service("echo", router, registry=ECHO_REGISTRY, data_root=tmp_path, instance=str(i)) for i in (1, 2, 3)]
    try:
        with rpc_client(router) as client:
            assert _wait_instances(client.instances, "echo", 3) == {"1", "2", "3"}
            pids = {client.call("echo", "pid", Echo(""), Echo).text for _ in range(30)}
            assert pids == {str(p.pid) for p in procs}, "sequential calls take turns over the replicas"
            with ThreadPoolExecutor(6) as pool:  # concurrent calls: the least busy replica gets the next one
                busy = [pool.submit(client.call, "echo", "sleep", Sleep(1.0), Sleep) for _ in range(6)]
                time.sleep(0.3)
                assert client.instances.in_flight("echo") == {"1": 2, "2": 2, "3": 2}
                assert all(c.result() == Sleep(1.0) for c in busy)
            os.kill(procs[0].pid, signal.SIGKILL)
            assert _wait_instances(client.instances, "echo", 2) == {"2", "3"}
            pids = {client.call("echo", "pid", Echo(""), Echo).text for _ in range(20)}
            assert pids == {str(p.pid) for p in procs[1:]}
    finally:
        for p in procs:
            stop_process(p)


def test_the_shared_key_still_reaches_one_replica(router, tmp_path):
    """A caller that picks no instance (a raw Zenoh get) gets exactly one reply: Zenoh chooses the replica."""
    import zenoh

    procs = [spawn_service("echo", router, registry=ECHO_REGISTRY, data_root=tmp_path, instance=str(i)) for i in (1, 2)]
    try:
        with rpc_client(router) as client:
            _wait_instances(client.instances, "echo", 2)
            replies = list(client.session.get(method_key("echo", "echo"), payload=b'{"text":"x"}', timeout=5,
                                              target=zenoh.QueryTarget.BEST_MATCHING))
            assert [r.ok.payload.to_bytes() for r in replies] == [b'{"text":"x","n":1}']
    finally:
        for p in procs:
            stop_process(p)


def test_a_replica_that_dies_mid_call_is_passed_over_at_once(router, tmp_path):
    """kill -9 during a call: the caller sees it fail as `no service` and its next call goes to another replica,
    before the dead one's liveliness token is even gone."""
    from shared.rpc import NoService

    procs = [spawn_service("echo", router, registry=ECHO_REGISTRY, data_root=tmp_path, instance=str(i)) for i in (1, 2)]
    try:
        with rpc_client(router) as client:
            _wait_instances(client.instances, "echo", 2)
            with ThreadPoolExecutor(2) as pool:  # one slow call on each replica, then one replica dies
                calls = [pool.submit(client.call, "echo", "sleep", Sleep(3.0), Sleep, 10.0) for _ in range(2)]
                time.sleep(0.5)
                os.kill(procs[0].pid, signal.SIGKILL)
                outcomes = sorted(type(c.exception()).__name__ for c in calls)
            assert outcomes == sorted(["NoneType", NoService.__name__])
            assert {client.call("echo", "pid", Echo(""), Echo).text for _ in range(4)} == {str(procs[1].pid)}
    finally:
        for p in procs:
            stop_process(p)


def test_launcher_replicas_and_kill_9_of_one_under_load_fails_no_call(tmp_path):
    """`srs up --replicas echo=3`: three processes; kill -9 of one while 8 callers call an idempotent method
    fails no call (the retry goes to a live replica) and the launcher brings the killed one back."""
    import subprocess
    import sys
    import threading

    import psutil

    from shared.liveliness import alive_instances
    from shared.rpc import RpcError
    from shared.testing import free_port
    from shared.zconfig import open_client

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = subprocess.Popen([sys.executable, "-m", "shared.cli", "up", "--listen", endpoint, "--registry", str(ECHO_REGISTRY),
                           "--data-root", str(tmp_path), "--replicas", "echo=3"], stdin=subprocess.DEVNULL, start_new_session=True)
    session = None
    try:
        deadline = time.monotonic() + 60
        while session is None:
            try:
                session = open_client(endpoint, 1000)
            except Exception:
                assert time.monotonic() < deadline, "launcher's router never listened"
        from shared.rpc import Client
        client = Client(session, "test", restart_wait_s=10.0)
        _wait_instances(client.instances, "echo", 3, 60)
        failures: list[str] = []
        calls = [0]
        stop = threading.Event()

        def caller() -> None:
            while not stop.is_set():
                try:
                    client.call("echo", "sleep", Sleep(0.05), Sleep, 5.0)
                    calls[0] += 1
                except RpcError as exc:
                    failures.append(str(exc))

        threads = [threading.Thread(target=caller) for _ in range(8)]
        for t in threads:
            t.start()
        time.sleep(1.0)
        victims = [c for c in psutil.Process(up.pid).children() if "--instance" in c.cmdline()
                   and c.cmdline()[c.cmdline().index("--instance") + 1] == "2"]
        assert len(victims) == 1
        victims[0].kill()
        time.sleep(2.0)
        stop.set()
        for t in threads:
            t.join(30)
        assert failures == [] and calls[0] > 50 and client.retries >= 1
        deadline = time.monotonic() + 60
        while ("echo", "2") not in alive_instances(session):
            assert time.monotonic() < deadline, "the killed replica was not restarted"
            time.sleep(0.2)
        assert (tmp_path / "logs" / "echo#2.log").exists()
    finally:
        if session is not None:
            session.close()
        stop_process(up)
