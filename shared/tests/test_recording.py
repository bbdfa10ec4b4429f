"""The recorder pairs every request with its reply, writes Foxglove-ready schemas, and survives kill -9."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import msgspec
from mcap.reader import make_reader

from shared.messages.backbone import Health, HealthRequest
from shared.messages.record import Exchange
from shared.recording import recorder
from shared.recording.logfile import recover, summarise
from shared.rpc import RemoteError
from shared.testing import rpc_client, running_service, spawn_service, stop_process, wait_alive
from shared.tests.conftest import ECHO_REGISTRY
from shared.tests.echo_service import Echo, Tick, build


def _wait_recorded(client, n: int, timeout: float = 20) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        extra = client.call("recorder", "_health", HealthRequest(), Health).extra
        if extra["written"] >= n:
            return extra
        time.sleep(0.1)
    raise AssertionError(f"recorder wrote {extra['written']} of {n}")


def _messages(path):
    with open(path, "rb") as f:
        return [(s, c, m) for s, c, m in make_reader(f).iter_messages()]


def _no_refs(node) -> bool:
    if isinstance(node, dict):
        return "$ref" not in node and "$defs" not in node and all(_no_refs(v) for v in node.values())
    if isinstance(node, list):
        return all(_no_refs(v) for v in node)
    return True


def test_recorder_pairs_every_request_with_its_reply(router, tmp_path):
    log = tmp_path / "run.mcap"
    n = 150
    with running_service("recorder", recorder.build, router, {"log": str(log)}), \
            running_service("echo", build, router):
        with running_service("caller", lambda ctx: None, router) as caller:
            for i in range(n):
                assert caller.client.call("echo", "echo", Echo(f"r{i}", i), Echo).n == i + 1
            try:
                caller.client.call("echo", "missing", Echo("gone"), Echo)
            except RemoteError:
                pass
            caller.client.call("echo", "tick", Tick(7), Tick)
        with rpc_client(router) as c:
            stats = _wait_recorded(c, n + 3)
        assert stats["dropped"] == 0 and stats["gaps"] == 0
    msgs = _messages(log)
    echo = [json.loads(m.data) for s, c, m in msgs if c.topic == "srs/v1/echo/echo"]
    assert len(echo) == n
    typed = [msgspec.json.decode(m.data, type=Exchange) for s, c, m in msgs if c.topic == "srs/v1/echo/echo"]
    assert msgspec.json.decode(typed[0].reply, type=Echo) == Echo("r0", 1)  # replies decode with the message type
    assert len({e["id"] for e in echo}) == n
    for e in echo:
        assert e["caller"] == "caller" and e["callee"] == "echo" and e["outcome"] == "ok"
        assert e["reply"]["n"] == e["request"]["n"] + 1 and e["reply"]["text"] == e["request"]["text"]
        assert e["reply_ns"] >= e["request_ns"] and e["latency_ms"] > 0
    assert sorted(e["seq"] for e in echo) == list(range(1, n + 1))
    missing = [json.loads(m.data) for s, c, m in msgs if c.topic == "srs/v1/echo/missing"]
    assert missing[0]["outcome"] == "error" and missing[0]["error"]["code"] == "not_found"
    ticks = [(s, json.loads(m.data)) for s, c, m in msgs if c.topic == "srs/v1/echo/ticks"]
    assert ticks and ticks[0][1] == {"count": 7}
    for schema, channel, _ in msgs:
        body = json.loads(schema.data)
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        assert body["type"] == "object" and _no_refs(body)
    echo_schema = json.loads(next(s for s, c, m in msgs if c.topic == "srs/v1/echo/echo").data)
    assert echo_schema["properties"]["request"]["properties"]["text"]["type"] == "string"
    assert json.loads(ticks[0][0].data)["properties"]["count"]["type"] == "integer"
    summary = summarise(log)
    assert summary["metadata"]["recorder"]["written"] == str(n + 3)
    row = next(c for c in summary["channels"] if c["topic"] == "srs/v1/echo/echo")
    assert row["count"] == n and row["p99_ms"] >= row["p50_ms"] > 0


def test_sigkilled_recorder_loses_at_most_the_last_second_and_recovers(router, tmp_path):
    log = tmp_path / "cut.mcap"
    proc = spawn_service("recorder", router, {"log": str(log), "flush_s": "0.2"}, registry=ECHO_REGISTRY, data_root=tmp_path)
    try:
        wait_alive(router, "recorder", 20)
        with running_service("echo", build, router), running_service("caller", lambda ctx: None, router) as caller:
            for i in range(100):
                caller.client.call("echo", "echo", Echo("x", i), Echo)
            with rpc_client(router) as c:
                _wait_recorded(c, 100)
            time.sleep(1.0)  # the data written more than a flush period ago must be on disk
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(10)
    finally:
        stop_process(proc)
    with open(log, "rb") as f:
        try:
            cut_summary = make_reader(f).get_summary()
        except Exception:  # the reader trips over the torn tail
            cut_summary = None
    assert cut_summary is None  # cut short: no summary section, unreadable as an indexed file
    fixed = tmp_path / "fixed.mcap"
    counts = recover(log, fixed)
    assert counts["messages"] >= 100
    with open(fixed, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count == counts["messages"]
    echo = [json.loads(m.data) for s, c, m in _messages(fixed) if c.topic == "srs/v1/echo/echo"]
    assert sorted(e["request"]["n"] for e in echo) == list(range(100))
    out = subprocess.run([sys.executable, "-m", "shared.cli", "log", "info", str(fixed), "--json"],
                         capture_output=True, text=True, timeout=60)
    info = json.loads(out.stdout)
    assert next(c for c in info["channels"] if c["topic"] == "srs/v1/echo/echo")["count"] == 100


def test_a_publication_made_while_a_service_builds_gets_its_real_schema(router, tmp_path):
    log = tmp_path / "early.mcap"

    def publishes_while_building(ctx):
        ctx.declare_topic("ticks", Tick)
        ctx.publish("ticks", Tick(1))  # like the KB publishing its map's reset while it starts
        time.sleep(1.0)  # ... and then going on building while the recorder asks for the schema
        ctx.server.add("tick", Tick, Tick, lambda r: r)

    with running_service("recorder", recorder.build, router, {"log": str(log)}):
        with running_service("early", publishes_while_building, router):
            with rpc_client(router) as c:
                _wait_recorded(c, 1)
    ticks = [s for s, c, m in _messages(log) if c.topic == "srs/v1/early/ticks"]
    assert ticks and ticks[0].name == "srs.early.Tick"
    assert json.loads(ticks[0].data)["properties"]["count"]["type"] == "integer"


def test_a_robots_own_service_gets_its_schema_not_a_generic_one(router, tmp_path):
    log = tmp_path / "fleet.mcap"
    with running_service("recorder", recorder.build, router, {"log": str(log)}):
        with running_service("echo/r1", build, router):  # a fleet robot's service: keys srs/v1/echo/r1/...
            with rpc_client(router) as c:
                c.call("echo/r1", "tick", Tick(3), Tick)
                _wait_recorded(c, 2)
    ticks = [s for s, c, m in _messages(log) if c.topic == "srs/v1/echo/r1/ticks"]
    assert ticks and ticks[0].name == "srs.echo.Tick"
    assert json.loads(ticks[0].data)["properties"]["count"]["type"] == "integer"
