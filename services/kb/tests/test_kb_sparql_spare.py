"""The spare query process: after a query stopped at its cap, the next one runs on a process started (and loaded
with the store) before the kill, so nothing is started or loaded on its path; the query processes run at a lower CPU
priority than the KB; and the KB's reads keep answering through a flood of runaway queries. Real processes, real
kills, the real kb service over Zenoh on loopback."""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

from services.kb.knowledge_base import KnowledgeBase
from shared.errors import DomainError
from shared.liveliness import wait_alive
from shared.messages.backbone import Health, HealthRequest
from shared.messages.kb import Detected, LocationRequest, ObjectInfo, SparqlReply, SparqlRequest
from shared.rpc import CallTimeout, Client, RpcError
from shared.testing import rpc_client, running_router, spawn_service, stop_process, until

_RUNAWAY = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i . ?j ?k ?l }"
_SMALL = "ASK { map:Table0 a srs:Table }"


def _sparql(client: Client) -> dict[str, Any]:
    return client.call("kb", "_health", HealthRequest(), Health).extra["sparql"]


def _gone(pid: int) -> bool:
    """No such process, or only its exit status left (a zombie nobody reaped yet)."""
    try:
        return _state(pid) == "Z"
    except OSError:
        return True


def _state(pid: int) -> str:
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]


def _group_nice(pid: int) -> int | None:
    """The nice value of `pid`'s autogroup (its session's share of the CPU), None where the kernel has none."""
    try:
        return int(Path(f"/proc/{pid}/autogroup").read_text().split()[-1])
    except OSError:
        return None


def _spare_ready(endpoint: str, client: Client) -> dict[str, Any]:
    """Once the kb is alive: one small query (its process starts), then the stats once a spare waits beside it."""
    wait_alive(endpoint, "kb", 60, client.session)
    assert client.call("kb", "sparql", SparqlRequest(_SMALL), SparqlReply, timeout=30).boolean is True
    return until(lambda: (s := _sparql(client))["spare_pid"] and s, 60, "a spare query process")


def test_after_a_query_stopped_at_its_cap_the_next_runs_on_the_spare_started_before(tmp_path: Path) -> None:
    with running_router() as endpoint, rpc_client(endpoint) as client:
        kb = spawn_service("kb", endpoint, {"sparql_timeout": "1"}, data_root=tmp_path)
        try:
            before = _spare_ready(endpoint, client)
            assert before["pid"] and before["spare_pid"] != before["pid"] and before["spare_version"] >= 1
            for pid in (before["pid"], before["spare_pid"]):
                assert os.getpriority(os.PRIO_PROCESS, pid) > os.getpriority(os.PRIO_PROCESS, kb.pid), pid
                assert os.getsid(pid) == pid and _group_nice(pid) in (None, _group_nice(kb.pid) + 10), pid
            with pytest.raises(RpcError) as err:
                client.call("kb", "sparql", SparqlRequest(_RUNAWAY), SparqlReply, timeout=30)
            assert err.value.code == "timeout" and _gone(before["pid"])
            assert client.call("kb", "sparql", SparqlRequest(_SMALL), SparqlReply, timeout=30).boolean is True
            after = _sparql(client)
            assert after["pid"] == before["spare_pid"]  # the process that existed before the kill answered
            assert after["loads_on_request"] == before["loads_on_request"]  # and held the store already
            assert after["stopped"] == before["stopped"] + 1
        finally:
            stop_process(kb)


def test_a_kb_killed_mid_query_takes_its_query_processes_with_it(tmp_path: Path) -> None:
    with running_router() as endpoint, rpc_client(endpoint) as client:
        kb = spawn_service("kb", endpoint, {"sparql_timeout": "60"}, data_root=tmp_path)
        try:
            before = _spare_ready(endpoint, client)
            runaway = threading.Thread(target=lambda: _code_of(client, _RUNAWAY))
            runaway.start()
            until(lambda: _state(before["pid"]) == "R", 30, "the query running")
            os.kill(kb.pid, signal.SIGKILL)  # its own process only: the query processes have sessions of their own
            until(lambda: _gone(before["pid"]) and _gone(before["spare_pid"]), 10, "the query processes to end")
            runaway.join()
        finally:
            stop_process(kb)


def _code_of(client: Client, query: str) -> str:
    try:
        client.call("kb", "sparql", SparqlRequest(query), SparqlReply, timeout=10)
        return "ok"
    except RpcError as exc:
        return exc.code


def test_reads_keep_answering_through_a_flood_of_runaway_queries(tmp_path: Path) -> None:
    with running_router() as endpoint, rpc_client(endpoint) as client:
        kb = spawn_service("kb", endpoint, {"sparql_timeout": "1"}, data_root=tmp_path)
        try:
            before = _spare_ready(endpoint, client)
            outcomes: Counter[str] = Counter()

            def flood() -> None:
                for _ in range(3):
                    try:
                        client.call("kb", "sparql", SparqlRequest(_RUNAWAY), SparqlReply, timeout=60)
                        outcomes["answered"] += 1
                    except RpcError as exc:
                        outcomes[exc.code] += 1

            floods = [threading.Thread(target=flood) for _ in range(4)]
            for t in floods:
                t.start()
            reads = 0
            while any(t.is_alive() for t in floods):
                assert client.call("kb", "location_of", LocationRequest("MilkBox0"), ObjectInfo, timeout=10).parent == "Table0"
                reads += 1
            for t in floods:
                t.join()
            after = _sparql(client)
            assert outcomes["timeout"] >= 6 and reads >= 20, (outcomes, reads)
            assert after["stopped"] - before["stopped"] == outcomes["timeout"]
            assert after["loads_on_request"] == before["loads_on_request"], after  # no query loaded the store itself
        finally:
            stop_process(kb)


def test_the_spare_follows_the_store_when_it_changes(kb: KnowledgeBase) -> None:
    kb.sparql(_SMALL, 1)
    kb.update(Detected("MilkBox0", "Dishwasher0", -2.95, 0.2, 0.95))
    assert kb.sparql("ASK { map:MilkBox0 srs:aboveOf map:Dishwasher0 }", 1).boolean is True  # the active one reloads
    until(lambda: kb.sparql_status()["spare_version"] == kb.version, 60, "the spare to load the changed store")
    loads = kb.sparql_status()["loads_on_request"]
    with pytest.raises(DomainError) as err:
        kb.sparql(_RUNAWAY, 1)
    assert err.value.code == "timeout"
    assert kb.sparql("ASK { map:MilkBox0 srs:aboveOf map:Dishwasher0 }", 1).boolean is True
    assert kb.sparql_status()["loads_on_request"] == loads


def _query_processes(kb_pid: int) -> list[int]:
    """The query processes the kb has started that are still there."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            if (entry.name.isdigit() and int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1]) == kb_pid
                    and b"services.kb.sparql_worker" in (entry / "cmdline").read_bytes()):
                found.append(int(entry.name))
        except OSError:
            continue
    return found


def _outcome(client: Client, timeout: float) -> str:
    """What a small query gets: "ok", the kb's error code, or "gave up" when the caller's own timeout came first."""
    try:
        client.call("kb", "sparql", SparqlRequest(_SMALL), SparqlReply, timeout=timeout)
        return "ok"
    except CallTimeout:
        return "gave up"
    except RpcError as exc:
        return exc.code


def _at_once(client: Client, n: int, timeout: float) -> Counter[str]:
    outcomes: Counter[str] = Counter()
    calls = [threading.Thread(target=lambda: outcomes.update([_outcome(client, timeout)])) for _ in range(n)]
    for t in calls:
        t.start()
    for t in calls:
        t.join()
    return outcomes


def test_a_query_process_starved_at_start_up_holds_no_call_past_its_callers_patience(tmp_path: Path) -> None:
    """The first query process is stopped (SIGSTOP) as it starts: a query waits for it only as long as its caller
    does, calls their callers gave up leave their places in the lane, so a later caller hears the kb's own `timeout`
    rather than `unavailable`; a lane truly full of waiting callers still refuses with `unavailable`; once the process
    goes on, queries are answered."""
    with running_router() as endpoint, rpc_client(endpoint) as client:
        kb = spawn_service("kb", endpoint, {"sparql_timeout": "1"}, data_root=tmp_path)
        stopped: list[int] = []
        try:
            wait_alive(endpoint, "kb", 60, client.session)

            def stop_the_first() -> None:
                while not (pids := _query_processes(kb.pid)):
                    pass
                os.kill(pids[0], signal.SIGSTOP)
                stopped.append(pids[0])
            stopper = threading.Thread(target=stop_the_first, daemon=True)
            stopper.start()
            with pytest.raises(RpcError) as first:
                client.call("kb", "sparql", SparqlRequest(_SMALL), SparqlReply, timeout=2)
            assert first.value.code == "timeout" and "no query process was ready" in first.value.message, first.value
            stopper.join(10)
            assert stopped and _state(stopped[0]) == "T"
            _at_once(client, 12, timeout=1)  # most give up waiting in the lane
            assert _outcome(client, timeout=3) == "timeout"  # the kb's answer: their places were free again
            full = _at_once(client, 8, timeout=5)  # one waits for the process, four in the lane: the rest refused
            assert full["unavailable"] >= 1 and set(full) <= {"unavailable", "timeout", "gave up"}, full
            os.kill(stopped[0], signal.SIGCONT)
            assert _outcome(client, timeout=30) == "ok"
        finally:
            for pid in stopped:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGCONT)
            stop_process(kb)
