"""Answer the grounding messages from explicit geometry: validate, compute, convert to replies.

Both the services (after asking the KB) and the offline CLI come through here.
"""

from __future__ import annotations

import shapely
from shapely.geometry.base import BaseGeometry

from services.grounding.clutter import FailedFrom
from services.grounding.errors import BadScene
from services.grounding.grasp import ground_grasp, reach_check
from services.grounding.obstacles import Capsule, Obstacles, Patch
from services.grounding.people import person_capsules
from services.grounding.reserved import reserved_patches, standing_discs
from services.grounding.scan import scan_plan
from services.grounding.validation import check_errors, check_finite, check_obstacles
from shared.geometry import Point2, Pose2D
from shared.messages.grounding import (
    GraspReply,
    GraspRequest,
    MultiPolygon,
    Polygon,
    ReachReply,
    ReachRequest,
    RejectedPose,
    Ring,
    ScanReply,
    ScanRequest,
)
from shared.profile import load_profile


def multipolygon(geom: BaseGeometry) -> MultiPolygon:
    """A shapely polygonal geometry as a MultiPolygon message."""
    parts = shapely.get_parts(geom)
    polygons = [p for p in parts if isinstance(p, shapely.Polygon) and not p.is_empty]
    return MultiPolygon([Polygon([Ring(Point2.of(ring.coords)) for ring in (p.exterior, *p.interiors)]) for p in polygons], "MultiPolygon")


def answer_grasp(req: GraspRequest) -> GraspReply:
    """ground(near, base_region(grasp(Obj))) for a request with explicit geometry."""
    check_finite(req)
    if req.object is None:
        raise BadScene("the grasp request needs the object's location (or an object_id for the KB)")
    check_obstacles(req.furniture, req.cylinders, req.walls)
    e = check_errors(req.e_nav, req.e_obj)
    profile = load_profile(req.profile)
    check_obstacles(req.clutter, [], [])
    bodies: list[Capsule | Patch] = [*person_capsules(req.people, req.arrive_s), *standing_discs(req.standing),
                                     *reserved_patches(req.reserved)]  # where the fleet's robots stand and are heading
    obstacles = Obstacles(req.furniture, req.cylinders, req.walls, bodies)
    g = ground_grasp(req.object, req.robot, obstacles, profile, e, req.clutter, req.object_yaw,
                     failed=[FailedFrom(f.grasp_type, f.bearing_deg) for f in req.failed], sweep=req.sweep)
    p, r = g.pose, g.region
    return GraspReply(
        pose=Pose2D(p.x, p.y, p.yaw),
        c=p.c,
        c_star=p.c_star,
        RL=r.RL,
        alpha=r.alpha,
        branch=r.branch,
        band=r.band,
        centre=r.centre,
        bounded_by=r.bounded_by,
        region=multipolygon(r.polygon),
        object=req.object,
        layer=g.layer,
        open_types=g.open_types,
    )


def answer_reach(req: ReachRequest) -> ReachReply:
    """The reach re-check after detection (thesis eq. 4.4; docs/design.md §2.5)."""
    check_finite(req)
    e = check_errors(req.e_nav, req.e_obj)
    r = reach_check(req.pose, req.object, load_profile(req.profile), e, req.open_types)
    return ReachReply(r.reach, r.threshold, r.grasp_here, r.layer)


def answer_scan(req: ScanRequest) -> ScanReply:
    """ground(near, base_poses(search(workspace))) for a request naming a piece of its explicit furniture."""
    check_finite(req)
    check_obstacles(req.furniture, req.cylinders, req.walls)
    parents = [b for b in req.furniture if b.name == req.workspace]
    if not parents:
        known = ", ".join(b.name for b in req.furniture) or "none"
        raise BadScene(f"workspace {req.workspace!r} is not among the furniture (known: {known})")
    profile = load_profile(req.profile)
    plan = scan_plan(parents[0], req.robot, Obstacles(req.furniture, req.cylinders, req.walls), req.walls, profile)
    return ScanReply(
        workspace=req.workspace,
        poses=plan.poses,
        rejected=[RejectedPose(p.x, p.y, p.yaw, why) for p, why in plan.rejected],
    )
