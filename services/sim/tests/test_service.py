"""The sim service over the Zenoh backbone: typed replies, typed errors, the state stream's source, the pace option
and stop."""

from __future__ import annotations

import threading
import time

import pytest

from services.sim.service import build
from shared.geometry import Pose2D
from shared.messages import sim as m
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
