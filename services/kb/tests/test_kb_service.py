"""The kb service over real Zenoh on loopback: every method, events, typed errors, kill -9 durability."""

from __future__ import annotations

import queue
import signal
import threading
import time
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path

import msgspec
import pytest

from services.kb.service import build
from shared.keys import topic_key
from shared.messages import kb as m
from shared.rpc import Client, RemoteError
from shared.service import ServiceContext
from shared.testing import rpc_client, running_router, running_service, spawn_service, stop_process, wait_alive
from shared.zconfig import open_client


def _served(tmp_path: Path, endpoint: str) -> AbstractContextManager[ServiceContext]:
    return running_service("kb", build, endpoint, options={"store": str(tmp_path / "store"), "sparql_timeout": "1"})


def _code(call: Callable[[], object]) -> str:
    with pytest.raises(RemoteError) as err:
        call()
    return err.value.code


def test_every_method_answers_and_changes_are_published(tmp_path: Path) -> None:
    with running_router() as endpoint, _served(tmp_path, endpoint), rpc_client(endpoint) as client:
        events: queue.Queue[m.KbEvent] = queue.Queue()
        session = open_client(endpoint)
        try:
            session.declare_subscriber(topic_key("kb", "events"),
                                       lambda s: events.put(msgspec.json.decode(s.payload.to_bytes(), type=m.KbEvent)))
            assert client.call("kb", "places", m.PlacesRequest(), m.PlacesReply).robot_at == "home"
            reset = client.call("kb", "reset", m.Reset("salford-house"), m.ResetReply)
            assert (reset.map, reset.furniture, reset.objects) == ("salford-house", 16, 8)
            loc = client.call("kb", "location_of", m.LocationRequest("MilkBox1"), m.ObjectInfo)
            assert (loc.parent, loc.location.z) == ("KitchenTable1", pytest.approx(0.84))
            spatial = client.call("kb", "spatial_info_of", m.SpatialInfoRequest(), m.SpatialInfoReply)
            assert len(spatial.furniture) == 16 and len(spatial.walls) == 11 and len(spatial.cylinders) == 1
            ws = client.call("kb", "workspace_of", m.WorkspaceRequest("MilkBox1"), m.WorkspaceReply)
            assert ws.workspaces[0].furniture.name == "KitchenTable1" and ws.workspaces[0].believed
            assert len(client.call("kb", "objects", m.ObjectsRequest(), m.ObjectsReply).objects) == 8
            done = client.call("kb", "update", m.UpdateRequest(m.Detected("MilkBox1", "KitchenTable1", 2.01, 5.36, 0.84)),
                               m.UpdateReply)
            facts = client.call("kb", "facts", m.FactsRequest("MilkBox1"), m.FactsReply)
            assert ["located", "MilkBox1", "KitchenTable1"] in facts.atom_lists()
            ask = client.call("kb", "sparql", m.SparqlRequest("ASK { map:MilkBox1 srs:detected true }"), m.SparqlReply)
            assert ask.boolean is True
            seen = [events.get(timeout=10.0) for _ in range(2)]
            assert [e.version for e in seen] == [reset.version, done.version]
            assert seen[0].change == m.Reset("salford-house") and isinstance(seen[1].change, m.Detected)
        finally:
            session.close()


def test_bad_input_gets_typed_errors_and_the_service_keeps_serving(tmp_path: Path) -> None:
    with running_router() as endpoint, _served(tmp_path, endpoint), rpc_client(endpoint) as client:
        assert _code(lambda: client.call("kb", "update", m.UpdateRequest(m.Grasped("Ghost0")), m.UpdateReply)) == "not_found"
        assert _code(lambda: client.call_raw("kb", "update", b'{"change": {"kind": "teleported"}}', m.UpdateReply)) == "bad_request"
        assert _code(lambda: client.call("kb", "reset", m.Reset("atlantis"), m.ResetReply)) == "bad_request"
        assert _code(lambda: client.call("kb", "sparql", m.SparqlRequest("DELETE WHERE { ?s ?p ?o }"), m.SparqlReply)) == "bad_request"
        runaway = m.SparqlRequest("SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i . ?j ?k ?l }")
        assert _code(lambda: client.call("kb", "sparql", runaway, m.SparqlReply, timeout=30)) == "timeout"  # at its cap, which a busy machine stretches (up to 10 times)
        assert client.call("kb", "location_of", m.LocationRequest("MilkBox0"), m.ObjectInfo).parent == "Table0"


def _detect(client: Client, x: float) -> int:
    return client.call("kb", "update", m.UpdateRequest(m.Detected("MilkBox0", "Table0", x, 0.79, 0.84)), m.UpdateReply).version


def test_an_acknowledged_update_survives_kill_9(tmp_path: Path) -> None:
    options = {"store": str(tmp_path / "store")}
    with running_router() as endpoint, rpc_client(endpoint) as client:
        proc = spawn_service("kb", endpoint, options, data_root=tmp_path)
        try:
            wait_alive(endpoint, "kb", 30.0)
            versions = [_detect(client, float(i)) for i in range(50)]
        finally:
            stop_process(proc, signal.SIGKILL)
        wait_alive(endpoint, "kb", 10.0, present=False)
        proc = spawn_service("kb", endpoint, options, data_root=tmp_path)
        try:
            wait_alive(endpoint, "kb", 30.0)
            loc = client.call("kb", "location_of", m.LocationRequest("MilkBox0"), m.ObjectInfo)
            assert (loc.location.x, loc.detected) == (49.0, True)
            assert _detect(client, 50.0) == versions[-1] + 1
        finally:
            stop_process(proc)


def test_sparql_load_never_starves_location_reads(tmp_path: Path) -> None:
    runaway = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i . ?j ?k ?l }"
    codes: list[str] = []
    stop = threading.Event()
    with running_router() as endpoint, _served(tmp_path, endpoint):
        def flood() -> None:
            with rpc_client(endpoint) as c:
                while not stop.is_set():
                    codes.append(_code(lambda: c.call("kb", "sparql", m.SparqlRequest(runaway), m.SparqlReply, timeout=30)))
        threads = [threading.Thread(target=flood) for _ in range(12)]
        for t in threads:
            t.start()
        try:
            time.sleep(1.0)
            with rpc_client(endpoint) as c:
                for _ in range(20):  # each within a short timeout, though every SPARQL slot is busy for a second
                    assert c.call("kb", "location_of", m.LocationRequest("MilkBox0"), m.ObjectInfo, timeout=1.0).name == "MilkBox0"
        finally:
            stop.set()
            for t in threads:
                t.join()
    assert "unavailable" in codes and "timeout" in codes
