"""Every call is in the log whoever made it: the callee records what it serves, and the recorder joins
the caller's and the callee's records of one call into one that keeps both ends' timing."""

from __future__ import annotations

import time

import msgspec
from mcap.reader import make_reader

from shared.messages.backbone import Health, HealthRequest
from shared.messages.record import Exchange
from shared.recording import recorder
from shared.testing import rpc_client, running_service
from shared.tests.echo_service import Echo, build
from shared.zconfig import open_client


def _exchanges(path) -> list[Exchange]:
    with open(path, "rb") as f:
        return [msgspec.json.decode(m.data, type=Exchange) for _, c, m in make_reader(f).iter_messages()
                if c.topic == "srs/v1/echo/echo"]


def test_a_caller_that_records_nothing_is_in_the_log_and_a_recording_one_once(router, tmp_path) -> None:
    log = tmp_path / "run.mcap"
    with running_service("recorder", recorder.build, router, {"log": str(log), "flush_s": "0.1"}), \
            running_service("echo", build, router), rpc_client(router) as status:
        raw = open_client(router)  # the attacker of issue 13: a plain session, no attachment, no records
        try:
            replies = list(raw.get("srs/v1/echo/echo", payload=msgspec.json.encode(Echo("sneaky", 1)), timeout=5))
            assert replies and replies[0].ok is not None
        finally:
            raw.close()
        with running_service("caller", lambda ctx: None, router) as caller:
            for i in range(5):
                caller.client.call("echo", "echo", Echo(f"r{i}", i), Echo)
        deadline = time.monotonic() + 20
        while status.call("recorder", "_health", HealthRequest(), Health).extra["written"] < 6:
            assert time.monotonic() < deadline
            time.sleep(0.1)
    records = _exchanges(log)
    sneaky = [r for r in records if msgspec.json.decode(r.request).get("text") == "sneaky"]
    assert len(sneaky) == 1 and sneaky[0].side == "callee" and sneaky[0].caller == "unknown"
    paired = [r for r in records if r.caller == "caller"]
    assert len(paired) == 5 and {r.side for r in paired} == {"both"}
    for r in paired:  # both ends' timing: the caller's round trip holds the callee's handling
        assert r.served_ns is not None and r.request_ns <= r.served_ns <= r.reply_ns
        assert r.server_ms is not None and 0 <= r.server_ms <= r.latency_ms
