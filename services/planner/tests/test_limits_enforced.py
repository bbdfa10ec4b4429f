"""A solve's time and memory limits hold in every phase, grounding included, and `_health` keeps answering
meanwhile: the planner runs as a real process, each solve in its child; a task of 810,000 bindings (one action of
four parameters over 30 objects) is far more than a second and 256 MB of grounding."""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import psutil
import pytest

from shared.messages.backbone import Health, HealthRequest
from shared.messages.planner import SolveReply, SolveRequest
from shared.rpc import Client, RemoteError, RpcError
from shared.testing import rpc_client, running_router, spawn_service, stop_process, wait_alive

OBJECTS = 30
WIDE_DOMAIN = """(define (domain wide) (:predicates (p ?x) (r ?x) (q ?a ?b ?c ?d) (done))
 (:action a :parameters (?a ?b ?c ?d) :precondition (and (p ?a) (p ?b) (p ?c) (p ?d)) :effect (q ?a ?b ?c ?d))
 (:action finish :parameters (?a) :precondition (and (q ?a ?a ?a ?a) (r ?a)) :effect (done)))"""
WIDE_PROBLEM = (f"(define (problem w) (:domain wide) (:objects {' '.join(f'o{i}' for i in range(OBJECTS))}) "
                f"(:init {' '.join(f'(p o{i})' for i in range(OBJECTS))}) (:goal (done)))")
TINY_DOMAIN = "(define (domain t) (:predicates (done)) (:action go :parameters () :precondition () :effect (done)))"
TINY_PROBLEM = "(define (problem t) (:domain t) (:init) (:goal (done)))"
SLACK_S = 2.0  # past the limit: the child's kill and reaping, on a loaded machine


@pytest.fixture(scope="module")
def planner(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Client]:
    with running_router() as endpoint:
        proc = spawn_service("planner", endpoint, data_root=Path(tmp_path_factory.mktemp("planner")))
        try:
            wait_alive(endpoint, "planner", 60)
            with rpc_client(endpoint) as client:
                yield client
        finally:
            stop_process(proc)


def _health(client: Client) -> Health:
    return client.call("planner", "_health", HealthRequest(), Health, timeout=5)


def _solve_wide(client: Client, time_s: float, memory_mb: float) -> tuple[RemoteError, float, list[float]]:
    """Solve the wide task under the limits while another thread polls `_health`: the error, the solve's
    wall time, and every health poll's latency meanwhile."""
    deadline = time.monotonic() + 60
    while _health(client).extra["ready"] == 0 and time.monotonic() < deadline:  # a child started ahead
        time.sleep(0.05)
    polls: list[float] = []
    done = threading.Event()

    def poll() -> None:
        while not done.is_set():
            t0 = time.perf_counter()
            _health(client)
            polls.append(time.perf_counter() - t0)
            time.sleep(0.05)

    poller = threading.Thread(target=poll)
    t0 = time.perf_counter()
    poller.start()
    try:
        with pytest.raises(RemoteError) as err:
            client.call("planner", "solve", SolveRequest(WIDE_DOMAIN, WIDE_PROBLEM, time_limit_s=time_s,
                                                         memory_limit_mb=memory_mb), SolveReply, timeout=120)
    finally:
        elapsed = time.perf_counter() - t0
        done.set()
        poller.join()
    return err.value, elapsed, polls


def test_a_time_limit_stops_the_grounding(planner: Client) -> None:
    error, elapsed, polls = _solve_wide(planner, 1.0, 256.0)
    assert error.code == "no_solution" and "time limit of 1 s" in error.message, error
    assert elapsed < 1.0 + SLACK_S, elapsed
    assert len(polls) >= 3 and max(polls) < 0.5, polls  # health answered all along, at once
    assert _health(planner).extra["stopped"] >= 1


def test_a_memory_limit_stops_the_grounding_within_the_memory(planner: Client) -> None:
    planner.call("planner", "solve", SolveRequest(TINY_DOMAIN, TINY_PROBLEM), SolveReply, timeout=30)
    idle_mb = _health(planner).extra["last_peak_mb"]  # what a child holds for a tiny task
    error, elapsed, polls = _solve_wide(planner, 60.0, 256.0)
    assert error.code == "no_solution" and "memory limit of 256 MB" in error.message, error
    peak_mb = _health(planner).extra["last_peak_mb"]
    assert peak_mb <= idle_mb + 256.0 * 1.05, (peak_mb, idle_mb)
    assert elapsed < 60.0 and len(polls) >= 3 and max(polls) < 0.5, (elapsed, polls)


def test_the_planner_solves_again_after_its_limits_stopped_a_solve(planner: Client) -> None:
    reply = planner.call("planner", "solve", SolveRequest(TINY_DOMAIN, TINY_PROBLEM), SolveReply, timeout=30)
    assert [s.name for s in reply.steps] == ["go"]


def test_the_solve_processes_leave_with_a_killed_planner(tmp_path: Path) -> None:
    """kill -9 of the planner, in the middle of a long solve: its children (the one solving, the ones kept
    ready) are gone soon after, not orphaned."""
    with running_router() as endpoint, rpc_client(endpoint) as client:
        proc = spawn_service("planner", endpoint, data_root=tmp_path)
        try:
            wait_alive(endpoint, "planner", 60)

            def solve_long() -> None:
                with contextlib.suppress(RpcError):
                    client.call("planner", "solve", SolveRequest(WIDE_DOMAIN, WIDE_PROBLEM, time_limit_s=20.0,
                                                                 memory_limit_mb=2000.0), SolveReply, timeout=30)

            long = threading.Thread(target=solve_long)
            long.start()
            deadline = time.monotonic() + 30
            while _health(client).extra["solving"] == 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            children = psutil.Process(proc.pid).children(recursive=True)
            assert len(children) >= 2, children  # the solving one and a spare
            os.kill(proc.pid, signal.SIGKILL)
            long.join()
            _, alive = psutil.wait_procs(children, timeout=5.0)  # it would run 20 s
            assert not alive, alive
        finally:
            stop_process(proc)
