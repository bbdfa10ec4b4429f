"""The grounding-grasp service: ground(near, base_region(grasp(Obj))) and the reach re-check.

Methods on srs/v1/grounding-grasp/: `ground` (GraspRequest -> GraspReply), `reach` (ReachRequest ->
ReachReply). A request with an object_id asks the KB for the object's location and the obstacles.
"""

from __future__ import annotations

from services.grounding.answers import answer_grasp, answer_reach
from services.grounding.backbone import grasp_from_kb
from shared.messages.grounding import GraspReply, GraspRequest, ReachReply, ReachRequest
from shared.service import ServiceContext


def build(ctx: ServiceContext) -> None:
    """Register `ground` and `reach`."""

    def ground(req: GraspRequest) -> GraspReply:
        return answer_grasp(grasp_from_kb(ctx.client, req) if req.object_id else req)

    ctx.server.add("ground", GraspRequest, GraspReply, ground, idempotent=True)
    ctx.server.add("reach", ReachRequest, ReachReply, answer_reach, idempotent=True)
