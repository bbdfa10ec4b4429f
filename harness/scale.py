"""`srs bench scale`: grounding-grasp/ground with 1, 2 and 4 replicas and 4 and 16 concurrent callers, side by
side in one run, then failed calls while one replica is killed (kill -9) every 5 s and the launcher's supervisor
restarts it. The baseline is the single replica, measured in the same run; speed-ups are ratios to it.

Replicas run under the launcher's own Supervisor (router in this process, each replica its own OS process), and
the callers are threads sharing one service-style Client (spreading over live replicas, retrying idempotent
calls once), as a service calling grounding does.
"""

from __future__ import annotations

import itertools
import os
import random
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import psutil

from services.grounding.scene import environment_scene
from shared.bench import percentiles
from shared.environment import load_environment
from shared.geometry import Pose2D
from shared.launcher.registry import DEFAULT_REGISTRY, find, load_registry
from shared.launcher.supervisor import Supervisor
from shared.messages.grounding import GraspReply, GraspRequest
from shared.rpc import Client, RpcError
from shared.testing import free_port
from shared.zenoh_cli import ZenohOptions

SERVICE = "grounding-grasp"
KILL_EVERY_S = 5.0


@contextmanager
def replicas(n: int, data_root: Path) -> Iterator[tuple[Supervisor, Client]]:
    """`n` supervised grounding-grasp replicas behind a router of their own, and a client that sees them all."""
    spec = find(load_registry(DEFAULT_REGISTRY), SERVICE)
    network = ZenohOptions(listen=f"tcp/127.0.0.1:{free_port()}")
    sup = Supervisor([spec], network, data_root, DEFAULT_REGISTRY, replicas={SERVICE: n})
    sup.start()
    try:
        if missing := sup.wait_ready(120):
            raise TimeoutError(f"replicas not ready: {', '.join(missing)}")
        assert sup.session is not None
        client = Client(sup.session, "bench-scale", restart_wait_s=10.0)
        deadline = time.monotonic() + 30
        while len(client.instances.live(SERVICE)) < n:
            if time.monotonic() > deadline:
                raise TimeoutError(f"the client saw {len(client.instances.live(SERVICE))} of {n} replicas")
            time.sleep(0.05)
        try:
            yield sup, client
        finally:
            client.close()
    finally:
        sup.stop()


def scenes(rng: random.Random, poses: int = 3) -> list[GraspRequest]:
    """Grasp groundings as a fetch asks them: every object of the three maps, seen from a few robot poses."""
    out = []
    for name in ("ipa-kitchen", "milan-home", "salford-house"):
        for obj in load_environment(name).objects:
            out += [environment_scene(name, obj.name, Pose2D(rng.uniform(-1, 1), rng.uniform(-1, 1), 0.0))
                    for _ in range(poses)]
    return out


def groundable(client: Client, requests: list[GraspRequest]) -> list[GraspRequest]:
    """The requests the service grounds (some objects are out of reach from anywhere: a no_solution is no load)."""
    out = []
    for r in requests:
        try:
            client.call(SERVICE, "ground", r, GraspReply, timeout=30.0)
            out.append(r)
        except RpcError:
            pass
    return out


def cpu_seconds(pids: list[int]) -> float:
    """User + system CPU time the processes `pids` have used so far (gone ones count 0)."""
    total = 0.0
    for pid in pids:
        try:
            t = psutil.Process(pid).cpu_times()
            total += t.user + t.system
        except psutil.NoSuchProcess:
            pass
    return total


def load(client: Client, requests: list[GraspRequest], callers: int, seconds: float,
         during: Callable[[float], None] | None = None, replica_pids: list[int] | None = None) -> dict[str, Any]:
    """`callers` threads calling ground back to back for `seconds`; calls/s, latency, failures (and their kinds).
    `during(deadline)` runs in this thread meanwhile (the kills) and returns at the deadline."""
    latencies: list[float] = []
    failures: list[str] = []
    lock = threading.Lock()
    stop = threading.Event()

    def caller(offset: int) -> None:
        for i in itertools.count(offset):
            if stop.is_set():
                return
            t0 = time.perf_counter()
            try:
                client.call(SERVICE, "ground", requests[i % len(requests)], GraspReply, timeout=10.0)
            except RpcError as exc:
                with lock:
                    failures.append(exc.code)
                continue
            with lock:
                latencies.append(time.perf_counter() - t0)

    threads = [threading.Thread(target=caller, args=(k * 7,), daemon=True) for k in range(callers)]
    retries_before = client.retries
    pids = replica_pids or []
    cpu_before, own_before = cpu_seconds(pids), cpu_seconds([os.getpid()])
    start = time.perf_counter()
    for t in threads:
        t.start()
    if during is not None:
        during(start + seconds)
    else:
        time.sleep(seconds)
    stop.set()
    for t in threads:
        t.join(30)
    wall = time.perf_counter() - start
    used = cpu_seconds(pids) - cpu_before
    # cores the replicas got, and calls per replica CPU second: flat when scaling is limited by cores, not by us
    cpu = {"replicas_cpu_per_s": used / wall, "calls_per_replica_cpu_s": len(latencies) / used if used else 0.0,
           "callers_cpu_per_s": (cpu_seconds([os.getpid()]) - own_before) / wall} if pids else {}
    return {"calls_per_s": len(latencies) / wall, **cpu, **percentiles(latencies or [0.0]), "failed": len(failures),
            "failures": sorted(set(failures)), "retries": client.retries - retries_before}


class Killer:
    """Kills (-9) one running replica every KILL_EVERY_S seconds until the deadline; the supervisor restarts it."""

    def __init__(self, sup: Supervisor, rng: random.Random) -> None:
        self.sup = sup
        self.rng = rng
        self.kills = 0

    def __call__(self, deadline: float) -> None:
        while deadline - time.perf_counter() > KILL_EVERY_S:
            time.sleep(KILL_EVERY_S)
            if running := self.sup.running():
                self.rng.choice(running).kill()
                self.kills += 1
        time.sleep(max(0.0, deadline - time.perf_counter()))


def bench_scale(data_root: Path, seconds: float, kill_seconds: float, counts: tuple[int, ...] = (1, 2, 4),
                callers: tuple[int, ...] = (4, 16)) -> dict[str, Any]:
    """Every (replicas, callers) cell, the speed-ups against one replica, and the failures under kills."""
    requests = scenes(random.Random(0))
    cells: dict[str, Any] = {}
    for n in counts:
        with replicas(n, data_root / f"r{n}") as (sup, client):
            if n == counts[0]:
                requests = groundable(client, requests)
            load(client, requests, max(callers), 2.0)  # warm every replica's caches
            for c in callers:
                cells[f"replicas_{n}_callers_{c}"] = load(client, requests, c, seconds,
                                                          replica_pids=[p.pid for p in sup.running()])
    out: dict[str, Any] = {"cells": cells, "cores": os.cpu_count(), "distinct_requests": len(requests),
                           "load_average_1min": os.getloadavg()[0]}  # other processes on the machine take cores too
    for c in callers:
        base = cells[f"replicas_{counts[0]}_callers_{c}"]["calls_per_s"]
        for n in counts[1:]:
            out[f"speedup_{n}_vs_{counts[0]}_callers_{c}"] = cells[f"replicas_{n}_callers_{c}"]["calls_per_s"] / base
    with replicas(2, data_root / "kill") as (sup, client):
        kill = Killer(sup, random.Random(0))
        under = load(client, requests, max(callers), kill_seconds, during=kill)
    out["killing"] = {**under, "replicas": 2, "callers": max(callers), "kills": kill.kills, "every_s": KILL_EVERY_S}
    out["failed_calls_while_killing"] = under["failed"]
    return out
