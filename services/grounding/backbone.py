"""What both grounding services share on the backbone: asking the KB for geometry.

With an object id they ask the KB as in thesis 6.1.3: get(location_of(Obj), spatial_info_of(furniture))
for a grasp, get(workspace_of(Obj), spatial_info_of(furniture)) for a search.
"""

from __future__ import annotations

from typing import TypeVar

import msgspec

from shared.messages.grounding import GraspRequest, ScanRequest
from shared.messages.kb import (
    LocationRequest,
    ObjectInfo,
    SpatialInfoReply,
    SpatialInfoRequest,
    WorkspaceReply,
    WorkspaceRequest,
)
from shared.rpc import Client, RpcError

KB = "kb"
Req = TypeVar("Req")
Rep = TypeVar("Rep")


def _no_explicit_obstacles(req: GraspRequest | ScanRequest) -> None:
    """An object id brings the KB's obstacles; mixing in explicit furniture would be ambiguous."""
    if req.furniture:
        raise RpcError("bad_request", "give either object_id (the KB supplies the furniture) or explicit furniture")


def _spatial_info(client: Client) -> SpatialInfoReply:
    return client.call(KB, "spatial_info_of", SpatialInfoRequest(None), SpatialInfoReply)


def grasp_from_kb(client: Client, req: GraspRequest) -> GraspRequest:
    """The request with the KB's location of the object and its furniture, walls and cylinders filled in."""
    _no_explicit_obstacles(req)
    info = client.call(KB, "location_of", LocationRequest(req.object_id), ObjectInfo)
    if info.status != "on_workspace":
        raise RpcError("not_found", f"{req.object_id} is not on a workspace (status {info.status})")
    space = _spatial_info(client)
    return msgspec.structs.replace(
        req,
        object_id="",
        object=info.location,
        furniture=[f.box() for f in space.furniture],
        walls=[*space.walls, *req.walls],
        cylinders=[*space.cylinders, *req.cylinders],
    )


def scan_from_kb(client: Client, req: ScanRequest) -> ScanRequest:
    """The request with the chosen candidate workspace of the object and the KB's obstacles filled in."""
    _no_explicit_obstacles(req)
    reply = client.call(KB, "workspace_of", WorkspaceRequest(req.object_id), WorkspaceReply)
    names = [w.furniture.name for w in reply.workspaces]
    if not names:
        raise RpcError("not_found", f"no candidate workspace left for {req.object_id}")
    if req.workspace and req.workspace not in names:
        raise RpcError("not_found", f"{req.workspace} is not a candidate workspace of {req.object_id} ({', '.join(names)})")
    space = _spatial_info(client)
    return msgspec.structs.replace(
        req,
        object_id="",
        workspace=req.workspace or names[0],
        furniture=[f.box() for f in space.furniture],
        walls=[*space.walls, *req.walls],
        cylinders=[*space.cylinders, *req.cylinders],
    )
