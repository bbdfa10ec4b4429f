"""The attacker's forged records: a plain Zenoh session publishes broken and lying records on
srs-rec/v1/**; the recorder refuses and counts each, keeps writing, and the log stays valid."""

from __future__ import annotations

import json
import time

import msgspec
import pytest

from shared.messages.backbone import Health, HealthRequest
from shared.messages.record import Exchange
from shared.recording import recorder, validate
from shared.recording.logfile import summarise
from shared.testing import rpc_client, running_service
from shared.zconfig import open_client


def _record(**change: object) -> dict:
    now = time.time_ns()
    rec = {"id": "f00d", "caller": "coordinator", "callee": "kb", "method": "reset", "key": "srs/v1/kb/reset",
           "request_ns": now, "reply_ns": now + 1000, "latency_ms": 0.001, "outcome": "ok",
           "request": {"map": "ipa-kitchen"}, "reply": None, "process": "coordinator", "seq": 1}
    return rec | change


FORGED = {
    "reply_ns=-1 (killed the writer)": _record(reply_ns=-1),
    "request_ns=-1": _record(request_ns=-1, reply_ns=5),
    "reply before request": _record(reply_ns=time.time_ns() - 10**9),
    "a year ago": _record(request_ns=time.time_ns() - 365 * 86400 * 10**9, reply_ns=time.time_ns() - 365 * 86400 * 10**9),
    "negative latency": _record(latency_ms=-5.0),
    "seq 0": _record(seq=0),
    "seq 2^63": _record(seq=2**63),
    "times as strings": _record(request_ns="now"),
    "unknown field": _record(extra=1),
    "process not the key's": _record(process="kb"),
    "key not callee/method": _record(key="srs/v1/sim/navigate"),
    "a path for a name": _record(callee="../kb", key="srs/v1/../kb/reset"),
    "huge id": _record(id="x" * 10_000),
}


@pytest.mark.parametrize("why", FORGED)
def test_validation_refuses(why: str) -> None:
    with pytest.raises(validate.Refused):
        validate.exchange("srs-rec/v1/coordinator", json.dumps(FORGED[why]).encode(), time.time_ns())


def test_a_good_record_passes() -> None:
    rec = validate.exchange("srs-rec/v1/coordinator", json.dumps(_record()).encode(), time.time_ns())
    assert isinstance(rec, Exchange) and rec.process == "coordinator"


def test_forged_records_are_refused_counted_and_the_recorder_goes_on(router, tmp_path) -> None:
    log = tmp_path / "run.mcap"
    with running_service("recorder", recorder.build, router, {"log": str(log), "flush_s": "0.1"}), \
            rpc_client(router) as client:
        attacker = open_client(router)
        try:
            pub = attacker.declare_publisher("srs-rec/v1/coordinator")
            for rec in FORGED.values():
                pub.put(json.dumps(rec).encode())
            pub.put(b"\xff not json")
            pub.put(b"{" * 5_000_000)
            attacker.put("srs/v1/sim/world", b"not json either")
            time.sleep(0.5)  # past several flushes: a bad time would have killed the writer by now
            good = msgspec.json.encode(_record(id="good1", seq=5))
            pub.put(good)
            deadline = time.monotonic() + 20
            while (extra := client.call("recorder", "_health", HealthRequest(), Health).extra)["written"] < 1:
                assert time.monotonic() < deadline, extra
                time.sleep(0.1)
        finally:
            attacker.close()
        assert extra["refused"] == len(FORGED) + 3
    summary = summarise(log)
    assert summary["metadata"]["recorder"]["refused"] == str(len(FORGED) + 3)
    assert [c["count"] for c in summary["channels"] if c["topic"] == "srs/v1/kb/reset"] == [1]
