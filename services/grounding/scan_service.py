"""The grounding-scan service: ground(near, base_poses(search(workspace_of(Obj)))).

Method on srs/v1/grounding-scan/: `ground` (ScanRequest -> ScanReply). A request with an object_id
asks the KB for the object's candidate workspaces and the obstacles.
"""

from __future__ import annotations

from services.grounding.answers import answer_scan
from services.grounding.backbone import scan_from_kb
from shared.messages.grounding import ScanReply, ScanRequest
from shared.service import ServiceContext


def build(ctx: ServiceContext) -> None:
    """Register `ground`."""

    def ground(req: ScanRequest) -> ScanReply:
        return answer_scan(scan_from_kb(ctx.client, req) if req.object_id else req)

    ctx.server.add("ground", ScanRequest, ScanReply, ground, idempotent=True)
