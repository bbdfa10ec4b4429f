"""The grounding-grasp service: ground(near, base_region(grasp(Obj))) and the reach re-check.

Methods on srs/v1/grounding-grasp/: `ground` (GraspRequest -> GraspReply), `reach` (ReachRequest ->
ReachReply). A request with an object_id asks the KB for the object's location and the obstacles. Each grounding is
shown on viz/grounding (viz.py), on the simulator's timeline.
"""

from __future__ import annotations

from services.grounding.answers import answer_grasp, answer_reach
from services.grounding.backbone import grasp_from_kb
from services.grounding.viz import grasp_scene
from shared.messages import foxglove as fg
from shared.messages.grounding import GraspReply, GraspRequest, ReachReply, ReachRequest
from shared.rpc import MAX_REQUEST_BYTES
from shared.service import ServiceContext
from shared.viz.clock import ANY_SIM, SimClock


def build(ctx: ServiceContext) -> None:
    """Register `ground` and `reach`."""
    clock = SimClock(ctx.session, ANY_SIM)  # shared by a fleet: the latest clock of any robot
    ctx.on_close(clock.close)
    ctx.declare_topic("viz/grounding", fg.SceneUpdate)

    def ground(req: GraspRequest) -> GraspReply:
        scene = grasp_from_kb(ctx.client, req) if req.object_id else req
        reply = answer_grasp(scene)
        now = clock.now_ns()
        ctx.publish("viz/grounding", grasp_scene(scene, reply, now), now)
        return reply

    ctx.server.add("ground", GraspRequest, GraspReply, ground, idempotent=True, max_bytes=MAX_REQUEST_BYTES)  # a scene
    ctx.server.add("reach", ReachRequest, ReachReply, answer_reach, idempotent=True)
