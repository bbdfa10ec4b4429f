"""Both grounding services on a real Zenoh router, with the real KB service behind them."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from services.grounding.answers import answer_grasp
from services.grounding.grasp_service import build as build_grasp
from services.grounding.scan_service import build as build_scan
from services.grounding.scene import environment_scene
from shared.geometry import Box, Point3D, Pose2D
from shared.messages.grounding import GraspReply, GraspRequest, ReachReply, ReachRequest, ScanReply, ScanRequest
from shared.rpc import Client, RemoteError
from shared.testing import registered_build, rpc_client, running_router, running_service

ROBOT = Pose2D(0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def client() -> Iterator[Client]:
    with running_router() as endpoint, running_service("kb", registered_build("kb"), endpoint, {"map": "ipa-kitchen"}), \
            running_service("grounding-grasp", build_grasp, endpoint), \
            running_service("grounding-scan", build_scan, endpoint), rpc_client(endpoint) as c:
        yield c


def test_grasp_by_object_id_asks_the_kb(client: Client) -> None:
    reply = client.call("grounding-grasp", "ground", GraspRequest(robot=ROBOT, object_id="MilkBox0"), GraspReply)
    offline = answer_grasp(environment_scene("ipa-kitchen", "MilkBox0", ROBOT))
    assert reply.object == offline.object
    assert (reply.pose, reply.c, reply.branch, reply.band) == (offline.pose, offline.c, offline.branch, offline.band)
    assert reply.layer == "lower-middle"


def test_grasp_with_explicit_geometry_needs_no_kb(client: Client) -> None:
    req = GraspRequest(robot=ROBOT, object=Point3D(0.3, 0.0, 0.95), furniture=[Box("T", 0, 0, 0, 0.9, 0.9, 0.85)])
    reply = client.call("grounding-grasp", "ground", req, GraspReply)
    assert reply == answer_grasp(req)
    assert reply.region.type == "MultiPolygon" and reply.bounded_by == ["T"]


def test_scan_by_object_id_uses_the_believed_workspace(client: Client) -> None:
    reply = client.call("grounding-scan", "ground", ScanRequest(robot=ROBOT, object_id="MilkBox0"), ScanReply)
    assert reply.workspace == "Table0"
    assert (round(reply.poses[0].x, 3), round(reply.poses[0].y, 3), reply.poses[0].yaw) == (0.425, 0.16, -90.0)


def test_reach_check(client: Client) -> None:
    near = client.call("grounding-grasp", "reach", ReachRequest(Pose2D(-2.15, 0.2, 0.0), Point3D(-2.95, 0.2, 0.95)), ReachReply)
    far = client.call("grounding-grasp", "reach", ReachRequest(Pose2D(-1.9, 0.2, 0.0), Point3D(-2.95, 0.2, 0.95)), ReachReply)
    assert near.grasp_here and near.reach == 1.0
    assert not far.grasp_here and far.reach == 0.0
    assert near.threshold == pytest.approx(0.025 / 0.0707)


@pytest.mark.parametrize(
    "service, request_, code, text",
    [
        ("grounding-grasp", GraspRequest(robot=ROBOT, object_id="NoSuchThing"), "not_found", "NoSuchThing"),
        ("grounding-scan", ScanRequest(robot=ROBOT, object_id="NoSuchThing"), "not_found", "NoSuchThing"),
        ("grounding-grasp", GraspRequest(robot=ROBOT, object=Point3D(0, 0, 1.3)), "unreachable", "top"),
        ("grounding-grasp", GraspRequest(robot=ROBOT, object=Point3D(0, 0, 0.9), furniture=[Box("B", 0, 0, 0, 5, 5, 1)]),
         "no_solution", "best constraint value"),
        ("grounding-grasp", GraspRequest(robot=ROBOT, object=Point3D(0, 0, 0.9), furniture=[Box("B", 3, 0, 0, 0, 1, 1)]),
         "bad_request", "'B'"),
        ("grounding-grasp", GraspRequest(robot=ROBOT, object_id="MilkBox0", furniture=[Box("B", 3, 0, 0, 1, 1, 1)]),
         "bad_request", "either"),
        ("grounding-scan", ScanRequest(robot=ROBOT, workspace="Nowhere"), "bad_request", "Nowhere"),
    ],
)
def test_bad_input_gets_a_typed_error(client: Client, service: str, request_, code: str, text: str) -> None:
    reply_type = GraspReply if service == "grounding-grasp" else ScanReply
    with pytest.raises(RemoteError) as err:
        client.call(service, "ground", request_, reply_type)
    assert err.value.code == code and text in err.value.message
    assert client.call("grounding-grasp", "reach", ReachRequest(ROBOT, Point3D(0.8, 0, 0.95)), ReachReply).layer


def test_malformed_payload_is_a_bad_request(client: Client) -> None:
    with pytest.raises(RemoteError) as err:
        client.call_raw("grounding-grasp", "ground", b'{"robot": {"x": null, "y": 0}}', GraspReply)
    assert err.value.code == "bad_request"
