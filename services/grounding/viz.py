"""What a grounding shows in Foxglove (srs/v1/grounding-grasp/viz/grounding, srs/v1/grounding-scan/viz/scan): the FRS
plateau and support rings of the object's layer, the region R* filled and coloured by its membership c, p* as an
arrow, the obstacles grown by c * d_max (the cut set the region came from, thesis Sec. 4.3), the scan poses."""

from __future__ import annotations

import math
from typing import Any

import msgspec
import numpy as np
import shapely

from services.grounding.obstacles import Obstacles
from shared.geometry import Pose2D
from shared.messages import foxglove as fg
from shared.messages.grounding import GraspReply, GraspRequest, ScanReply
from shared.profile import load_profile

MAP = "map"
PLATEAU = fg.Color(0.1, 0.8, 0.2, 1.0)
SUPPORT = fg.Color(0.6, 0.6, 0.6, 1.0)
GROWN = fg.Color(0.9, 0.2, 0.2, 1.0)
P_STAR = fg.Color(1.0, 0.0, 1.0, 1.0)
SCAN = fg.Color(0.2, 0.6, 1.0, 1.0)
RING_SIDES = 96
CLIP_MARGIN = 0.5
LINE = 0.015
Z = 0.01
"""Height above the floor at which the grounding is drawn, so that it is not hidden in the floor."""


def membership_color(c: float, alpha: float = 0.6) -> fg.Color:
    """Red at membership 0 to green at 1."""
    c = min(1.0, max(0.0, c))
    return fg.Color(1.0 - c, c, 0.0, alpha)


def _loop(points: list[tuple[float, float]], color: fg.Color) -> fg.LinePrimitive:
    return fg.LinePrimitive(fg.LINE_LOOP, fg.Pose.at(0.0, 0.0), LINE, False, [fg.Point3(x, y, Z) for x, y in points], color, [], [])


def _circle(cx: float, cy: float, r: float, color: fg.Color) -> fg.LinePrimitive:
    a = np.linspace(0.0, 2 * math.pi, RING_SIDES, endpoint=False)
    return _loop([(cx + r * math.cos(t), cy + r * math.sin(t)) for t in a], color)


def _arrow(pose: Pose2D, color: fg.Color, length: float = 0.4) -> fg.ArrowPrimitive:
    return fg.ArrowPrimitive(fg.Pose.at(pose.x, pose.y, Z, pose.yaw), length * 0.75, 0.03, length * 0.25, 0.08, color)


def _fill(geom: shapely.Geometry, color: fg.Color) -> fg.TriangleListPrimitive:
    """A polygonal area as triangles (constrained Delaunay, so holes stay open)."""
    points = []
    for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(geom)):
        points += [fg.Point3(float(x), float(y), Z) for x, y in tri.exterior.coords[:3]]
    return fg.TriangleListPrimitive(fg.Pose.at(0.0, 0.0), points, color, [], [])


def _entity(stamp: fg.Time, name: str, text: str, **primitives: list[Any]) -> fg.SceneEntity:
    return msgspec.structs.replace(fg.SceneEntity(timestamp=stamp, frame_id=MAP, id=name, metadata=[fg.KeyValuePair("what", text)]),
                                   **primitives)


def grasp_scene(req: GraspRequest, reply: GraspReply, stamp_ns: int) -> fg.SceneUpdate:
    """One grasp grounding (its request with explicit geometry, and its reply) as a scene."""
    t = fg.Time.of(stamp_ns)
    layer = load_profile(req.profile).layer_at(reply.object.z)
    cx, cy = reply.object.x, reply.object.y
    region = shapely.MultiPolygon([shapely.Polygon(rings[0], rings[1:]) for rings in reply.region.coordinates()])
    reach = layer.r_c + layer.support + CLIP_MARGIN
    obstacles = Obstacles(req.furniture, req.cylinders, req.walls)
    grown = obstacles.grown(np.arange(len(obstacles)), reply.c * layer.r_in, (cx - reach, cy - reach, cx + reach, cy + reach))
    loops = [_loop([(float(x), float(y)) for x, y in ring.coords], GROWN) for part in shapely.get_parts(grown)
             if isinstance(part, shapely.Polygon) for ring in (part.exterior, *part.interiors)]
    entities = [
        _entity(t, "frs/plateau", f"C = 1 for |d - r_c| <= p ({layer.name})",
                lines=[_circle(cx, cy, layer.r_c - layer.plateau, PLATEAU), _circle(cx, cy, layer.r_c + layer.plateau, PLATEAU)]),
        _entity(t, "frs/support", "C > 0 for |d - r_c| < s",
                lines=[_circle(cx, cy, layer.r_c - layer.support, SUPPORT), _circle(cx, cy, layer.r_c + layer.support, SUPPORT)]),
        _entity(t, "region", f"R* at c = {reply.c:.2f}", triangles=[_fill(region, membership_color(reply.c))] if not region.is_empty else []),
        _entity(t, "p_star", f"p* = ({reply.pose.x:.2f}, {reply.pose.y:.2f}, {reply.pose.yaw:.0f} deg), c = {reply.c:.2f}",
                arrows=[_arrow(reply.pose, P_STAR)]),
        _entity(t, "grown", f"obstacles grown by c * d_max = {reply.c * layer.r_in:.2f} m", lines=loops),
    ]
    return fg.SceneUpdate([fg.SceneEntityDeletion(t, 1, "")], entities)


def scan_scene(reply: ScanReply, stamp_ns: int) -> fg.SceneUpdate:
    """The scan poses of one workspace as arrows (the first, the nearest, is driven to first)."""
    t = fg.Time.of(stamp_ns)
    return fg.SceneUpdate([fg.SceneEntityDeletion(t, 1, "")],
                          [_entity(t, "scan_poses", f"scan poses of {reply.workspace}", arrows=[_arrow(q, SCAN) for q in reply.poses])])
