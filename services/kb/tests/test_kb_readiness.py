"""Readiness: a KB's liveliness token comes only once every one of its methods is declared, so a caller that
calls the instant it sees the token (after a kill -9 and a restart) is answered; and `_health`, served while the
KB builds, never says healthy before its methods are all there. Real processes, killed for real."""

from __future__ import annotations

import os
import queue
import signal
import threading
from pathlib import Path

import zenoh

from shared.keys import alive_key
from shared.messages.backbone import Health, HealthRequest
from shared.messages.kb import (
    LocationRequest,
    ObjectInfo,
    ObjectsReply,
    ObjectsRequest,
    Reset,
    ResetReply,
    SparqlReply,
    SparqlRequest,
)
from shared.rpc import NoService, RpcError
from shared.testing import rpc_client, running_router, spawn_service, stop_process, wait_alive

KB_METHODS = {"_health", "_schema", "facts", "location_of", "objects", "places", "reset", "robots", "sparql", "spatial_info_of",
              "update", "workspace_of"}


def _alive_puts(session: zenoh.Session) -> tuple[queue.Queue[str], zenoh.Subscriber]:
    """Every arrival of the KB's token, as it happens (the callback only enqueues)."""
    arrivals: queue.Queue[str] = queue.Queue()
    sub = session.liveliness().declare_subscriber(
        alive_key("kb"), lambda s: arrivals.put(str(s.key_expr)) if s.kind == zenoh.SampleKind.PUT else None)
    return arrivals, sub


def test_the_first_calls_after_a_restart_are_answered_the_instant_the_kb_is_alive(tmp_path: Path) -> None:
    with running_router() as endpoint, rpc_client(endpoint) as client:
        arrivals, sub = _alive_puts(client.session)
        procs = []
        try:
            for attempt in range(3):
                procs.append(spawn_service("kb", endpoint, data_root=tmp_path))
                arrivals.get(timeout=60)  # the token: call at once, no wait, no retry
                sparql = client.call("kb", "sparql", SparqlRequest("SELECT ?s WHERE { ?s a srs:Table }"), SparqlReply,
                                     timeout=10)
                where = client.call("kb", "location_of", LocationRequest("MilkBox0"), ObjectInfo, timeout=10)
                reset = client.call("kb", "reset", Reset("ipa-kitchen"), ResetReply, timeout=30)  # the last declared
                assert sparql.form == "select" and where.name == "MilkBox0" and reset is not None, attempt
                os.kill(procs[-1].pid, signal.SIGKILL)
                procs[-1].wait()
                wait_alive(endpoint, "kb", 10, client.session, present=False)
        finally:
            sub.undeclare()
            for p in procs:
                stop_process(p)


def test_health_says_starting_until_every_method_is_declared(tmp_path: Path) -> None:
    """Poll `_health` as fast as possible while a KB starts: every healthy answer lists all its methods, and the
    poll saw the KB starting (it answers during its build) before it saw it healthy."""
    with running_router() as endpoint, rpc_client(endpoint) as client:
        seen: list[Health] = []
        stop = threading.Event()

        def poll() -> None:
            with rpc_client(endpoint) as poller:
                while not stop.is_set():
                    try:
                        seen.append(poller.call("kb", "_health", HealthRequest(), Health, timeout=2))
                    except (NoService, RpcError):
                        pass

        poller = threading.Thread(target=poll)
        poller.start()
        proc = spawn_service("kb", endpoint, data_root=tmp_path)
        try:
            wait_alive(endpoint, "kb", 60, client.session)
            client.call("kb", "objects", ObjectsRequest(), ObjectsReply, timeout=10)
        finally:
            stop.set()
            poller.join()
            stop_process(proc)
        healthy = [h for h in seen if h.healthy]
        assert healthy, "the KB never answered healthy"
        assert all(set(h.methods) == KB_METHODS for h in healthy), [h.methods for h in healthy if set(h.methods) != KB_METHODS]
        starting = [h for h in seen if not h.healthy]
        assert starting, "the poll never caught the KB building (it loads a map into its empty store meanwhile)"
        assert all(h.problem.startswith("starting") for h in starting), {h.problem for h in starting}
        assert seen.index(starting[0]) < seen.index(healthy[0])
