"""The sim service over the Zenoh backbone: typed replies, typed errors, the world stream's source, kept apart from
the `state` method in the log, the pace option and stop."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from services.sim.service import build
from shared.geometry import Pose2D
from shared.messages import sim as m
from shared.messages.backbone import Health, HealthRequest
from shared.recording import recorder
from shared.recording.check import check_log
from shared.rpc import Client
from shared.rpc.errors import RpcError
from shared.testing import rpc_client, running_router, running_service


def test_reset_navigate_and_typed_failures_over_the_backbone() -> None:
    with running_router() as endpoint, running_service("sim", build, endpoint), rpc_client(endpoint, caller="test") as client:
        reset = client.call("sim", "reset", m.ResetRequest("exp1"), m.ResetReply)
        assert reset.objects == ["MilkBox0"] and reset.env == "ipa-kitchen"
        nav = client.call("sim", "navigate", m.NavigateRequest(pose=Pose2D(-2.3, 0.159, 0.0)), m.NavigateReply)
        assert nav.exact and nav.sim_time == pytest.approx(nav.duration_s)
        seen = client.call("sim", "detect", m.DetectRequest("MilkBox0"), m.DetectReply)
        assert [d.name for d in seen.detections] == ["MilkBox0"]
        state = client.call("sim", "state", m.StateRequest(), m.SimState)
        assert state.sim_time == pytest.approx(seen.sim_time)
        with pytest.raises(RpcError) as err:
            client.call("sim", "reset", m.ResetRequest("exp9"), m.ResetReply)
        assert err.value.code == "not_found"
        with pytest.raises(RpcError) as err:
            client.call("sim", "navigate", m.NavigateRequest(pose=Pose2D(-3.2, 0.159, 0.0)), m.NavigateReply)
        assert err.value.code == "unreachable" and "Dishwasher0" in err.value.message


def test_paced_navigation_is_stopped_over_the_backbone() -> None:
    with running_router() as endpoint, running_service("sim", build, endpoint, {"pace": "5"}), rpc_client(endpoint) as client:
        client.call("sim", "reset", m.ResetRequest("exp1"), m.ResetReply)
        replies: list[m.NavigateReply] = []
        drive = threading.Thread(target=lambda: replies.append(client.call(
            "sim", "navigate", m.NavigateRequest(pose=Pose2D(-2.3, 0.159, 0.0)), m.NavigateReply)))
        drive.start()
        deadline = time.monotonic() + 20.0
        while client.call("sim", "state", m.StateRequest(), m.SimState).pose.x > -0.1 and time.monotonic() < deadline:
            time.sleep(0.02)
        stop = client.call("sim", "stop", m.StopRequest(), m.StopReply)
        drive.join(10.0)
        assert stop.stopped and [r.outcome for r in replies] == ["stopped"]
        assert -2.3 < replies[0].pose.x < -0.1 and replies[0].pose == stop.pose


def settled(client: Client, quiet_s: float = 1.0) -> None:
    """Wait until the recorder's count of written messages stays still for `quiet_s` (paired records wait a while)."""
    last, since = -1, time.monotonic()
    while time.monotonic() - since < quiet_s:
        written = client.call("recorder", "_health", HealthRequest(), Health).extra["written"]
        if written != last:
            last, since = written, time.monotonic()
        time.sleep(0.1)


def test_the_log_keeps_the_state_method_and_the_world_stream_in_channels_of_their_own(tmp_path: Path) -> None:
    log = tmp_path / "sim.mcap"
    with running_router() as endpoint, running_service("recorder", recorder.build, endpoint, {"log": str(log)}):
        with running_service("sim", build, endpoint), rpc_client(endpoint) as client:
            client.call("sim", "reset", m.ResetRequest("exp1"), m.ResetReply)
            client.call("sim", "navigate", m.NavigateRequest(pose=Pose2D(-2.3, 0.159, 0.0)), m.NavigateReply)
            state = client.call("sim", "state", m.StateRequest(), m.SimState)
            settled(client)
    checks = {c.topic: c for c in check_log(log)}
    assert [t for t, c in checks.items() if c.mixed or not c.ok] == []
    method, stream = checks["srs/v1/sim/state"], checks["srs/v1/sim/world"]
    assert method.records == method.messages == 1 and method.schema == "srs.Exchange.sim.state"
    assert stream.records == 0 and stream.messages == 3 and stream.schema == "srs.sim.SimState"
    assert state.pose.x == pytest.approx(-2.3, abs=0.05)
