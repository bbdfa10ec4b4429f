"""The grounding-scan service: ground(near, base_poses(search(workspace_of(Obj)))).

Method on srs/v1/grounding-scan/: `ground` (ScanRequest -> ScanReply). A request with an object_id
asks the KB for the object's candidate workspaces and the obstacles. The poses are shown on viz/scan (viz.py).
"""

from __future__ import annotations

from services.grounding.answers import answer_scan
from services.grounding.backbone import scan_from_kb
from services.grounding.viz import scan_scene
from shared.messages import foxglove as fg
from shared.messages.grounding import ScanReply, ScanRequest
from shared.rpc import MAX_REQUEST_BYTES
from shared.service import ServiceContext
from shared.viz.clock import ANY_SIM, SimClock


def build(ctx: ServiceContext) -> None:
    """Register `ground`."""
    clock = SimClock(ctx.session, ANY_SIM)  # shared by a fleet: the latest clock of any robot
    ctx.on_close(clock.close)
    ctx.declare_topic("viz/scan", fg.SceneUpdate)

    def ground(req: ScanRequest) -> ScanReply:
        reply = answer_scan(scan_from_kb(ctx.client, req) if req.object_id else req)
        now = clock.now_ns()
        ctx.publish("viz/scan", scan_scene(reply, now), now)
        return reply

    ctx.server.add("ground", ScanRequest, ScanReply, ground, idempotent=True, max_bytes=MAX_REQUEST_BYTES)  # a scene
