"""Replay: re-publish a log, verify live services against it, stand in for a service from it."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from shared.loopback import Echo
from shared.messages.backbone import Health, HealthRequest
from shared.recording import recorder
from shared.replay.log_reader import read
from shared.replay.republish import republish
from shared.replay.standin import RecordedAnswers, standin_build
from shared.replay.verify import verify
from shared.rpc import RemoteError
from shared.testing import rpc_client, running_service
from shared.tests.echo_service import Tick, build
from shared.zconfig import open_client


@pytest.fixture
def recorded(router, tmp_path):
    """A log of 20 echo calls, one typed error and a publication."""
    log = tmp_path / "session.mcap"
    with running_service("recorder", recorder.build, router, {"log": str(log)}), running_service("echo", build, router):
        with running_service("caller", lambda ctx: None, router) as caller:
            for i in range(20):
                caller.client.call("echo", "echo", Echo(f"q{i % 5}", i), Echo)
            with pytest.raises(RemoteError):
                caller.client.call("echo", "missing", Echo("nothing"), Echo)
            caller.client.call("echo", "tick", Tick(3), Tick)
        with rpc_client(router) as c:
            deadline = time.monotonic() + 20
            while c.call("recorder", "_health", HealthRequest(), Health).extra["written"] < 23:
                assert time.monotonic() < deadline
                time.sleep(0.05)
    return log


def test_verify_against_the_same_service_matches(router, recorded):
    with running_service("echo", build, router), rpc_client(router) as c:
        report = verify(c, read(recorded), lambda s: s == "echo")
    assert report.ok and report.checked == {"srs/v1/echo/echo": 20, "srs/v1/echo/missing": 1, "srs/v1/echo/tick": 1}


def test_verify_reports_a_changed_service_and_the_cli_exits_non_zero(router, recorded):
    def off_by_one(ctx):
        ctx.server.add("echo", Echo, Echo, lambda r: Echo(r.text, r.n + 2))
        ctx.server.add("missing", Echo, Echo, lambda r: r)
        ctx.server.add("tick", Tick, Tick, lambda r: r)

    with running_service("echo", off_by_one, router):
        out = subprocess.run([sys.executable, "-m", "shared.cli", "replay", str(recorded), "--verify", "--only", "echo",
                              "--connect", router], capture_output=True, text=True, timeout=120)
    assert out.returncode == 1
    assert "21 mismatches" in out.stderr and "MISMATCH srs/v1/echo/echo: 0/20 identical" in out.stderr
    assert "ok       srs/v1/echo/tick: 1/1 identical" in out.stderr


def test_stand_in_answers_from_the_log(router, recorded):
    answers = RecordedAnswers("echo", read(recorded))
    assert answers.methods == ["echo", "missing", "tick"]
    with running_service("echo", standin_build(answers), router), rpc_client(router) as c:
        assert c.call("echo", "echo", Echo("q3", 8), Echo) == Echo("q3", 9)
        with pytest.raises(RemoteError) as e:
            c.call("echo", "missing", Echo("nothing"), Echo)
        assert e.value.code == "not_found" and "no such thing: nothing" in e.value.message
        with pytest.raises(RemoteError) as e:
            c.call("echo", "echo", Echo("never asked", 0), Echo)
        assert e.value.code == "not_found" and "no recorded echo" in e.value.message


def test_republish_keeps_order_filters_topics_and_honours_rate(router, recorded):
    got: list[str] = []
    session = open_client(router)
    try:
        sub = session.declare_subscriber("srs-replay/**", lambda s: got.append(str(s.key_expr)))
        time.sleep(0.2)
        n = republish(session, read(recorded, topics=("srs/v1/echo/e*",)), rate=0)
        deadline = time.monotonic() + 5
        while len(got) < n and time.monotonic() < deadline:
            time.sleep(0.05)
        sub.undeclare()
    finally:
        session.close()
    assert n == 20 and got == ["srs-replay/srs/v1/echo/echo"] * 20
    all_msgs = list(read(recorded))
    span = (all_msgs[-1].log_time - all_msgs[0].log_time) / 1e9
    session = open_client(router)
    try:
        t = time.monotonic()
        republish(session, all_msgs, rate=0.5)  # half speed: takes about twice the recorded span
        assert time.monotonic() - t >= 1.9 * span
    finally:
        session.close()
    late = list(read(recorded, start_s=span / 2))
    assert 0 < len(late) < len(all_msgs)


def test_versions_are_compared_from_each_services_first() -> None:
    """A KB that counted 40 changes before the log was made still verifies; a version that moves differently
    does not."""
    from shared.replay.verify import VersionBases

    bases = VersionBases()
    first = bases.relative("kb", {"reply": {"map": "m", "version": 3}}, {"reply": {"map": "m", "version": 43}})
    assert first[0] == first[1] == {"reply": {"map": "m", "version": 0}}
    later = bases.relative("kb", {"reply": {"version": 5}}, {"reply": {"version": 45}})
    assert later[0] == later[1]
    skipped = bases.relative("kb", {"reply": {"version": 6}}, {"reply": {"version": 48}})
    assert skipped[0] != skipped[1]
    error = {"error": {"code": "not_found", "message": "x"}}
    assert bases.relative("kb", error, error) == (error, error)
