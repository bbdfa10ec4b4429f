"""The scan grounding block's core: base poses covering a workspace surface (thesis §6.1.2; docs/design.md §3).

Per side of the parent box, n = ceil(side / w) poses evenly spaced at d_robot outside the edge, where
w = 2 d_scanner tan(fov / 2) and d_scanner = sqrt(d_robot^2 + (h_sensor - h_parent)^2) (eq. 6.3); the
robot turns its working direction to the surface. Poses whose base footprint meets an obstacle or
leaves the map are dropped; the rest come nearest to the robot first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import shapely
from shapely.geometry.base import BaseGeometry

from services.grounding.obstacles import Obstacles
from shared.geometry import Box, Pose2D, Wall, wrap_deg
from shared.profile import RobotProfile, ScanSensor


@dataclass(frozen=True)
class ScanPlan:
    """Surviving poses (nearest first) and rejected candidates with their reasons."""

    poses: list[Pose2D]
    rejected: list[tuple[Pose2D, str]]


def scan_width(h_parent: float, sensor: ScanSensor) -> float:
    """w: the width of surface one scan covers from d_robot outside the edge."""
    d_scanner = math.hypot(sensor.d_robot, sensor.h_sensor - h_parent)
    return 2.0 * d_scanner * math.tan(math.radians(sensor.fov_deg) / 2.0)


def scan_candidates(parent: Box, profile: RobotProfile) -> list[Pose2D]:
    """Every candidate pose around `parent`, side by side: +x, -y, -x, +y of the piece's own frame."""
    sensor = profile.scan
    width = scan_width(parent.h, sensor)
    c, s = math.cos(math.radians(parent.yaw)), math.sin(math.radians(parent.yaw))
    hl, hw = parent.l / 2.0, parent.w / 2.0
    sides = [  # (outward normal angle in the piece's frame, stand-off point, along-side axis, side length)
        (0.0, (hl + sensor.d_robot, 0.0), (0.0, 1.0), parent.w),
        (-90.0, (0.0, -hw - sensor.d_robot), (1.0, 0.0), parent.l),
        (180.0, (-hl - sensor.d_robot, 0.0), (0.0, -1.0), parent.w),
        (90.0, (0.0, hw + sensor.d_robot), (-1.0, 0.0), parent.l),
    ]
    poses = []
    for normal, (u0, v0), (du, dv), length in sides:
        n = max(1, math.ceil(length / width - 1e-9))
        heading = wrap_deg(parent.yaw + normal + 180.0 + profile.working_direction_deg)
        for k in range(n):
            t = -length / 2.0 + (k + 0.5) * length / n
            u, v = u0 + t * du, v0 + t * dv
            poses.append(Pose2D(parent.x + c * u - s * v, parent.y + s * u + c * v, heading))
    return poses


def map_area(walls: Sequence[Wall]) -> BaseGeometry | None:
    """The floor the walls enclose, or None when they enclose nothing."""
    area = shapely.union_all(shapely.polygonize([shapely.LineString([w.a, w.b]) for w in walls]).geoms)
    return None if area.is_empty else area


def rejection(pose: Pose2D, obstacles: Obstacles, floor: BaseGeometry | None, clearance: float) -> str | None:
    """Why the base footprint at `pose` is unusable, or None if it is free."""
    centre = shapely.Point(pose.x, pose.y)
    hits = obstacles.near(centre, clearance)
    if len(hits):
        return "meets " + ", ".join(obstacles.names[i] for i in hits)
    if floor is not None and not floor.covers(centre):
        return "outside the map"
    return None


def scan_plan(parent: Box, robot: Pose2D, obstacles: Obstacles, walls: Sequence[Wall], profile: RobotProfile) -> ScanPlan:
    """Scan poses for `parent`; `obstacles` holds every piece of furniture (parent included), cylinders and walls."""
    floor = map_area(walls)
    poses, rejected = [], []
    for pose in scan_candidates(parent, profile):
        reason = rejection(pose, obstacles, floor, profile.scan.clearance)
        if reason is None:
            poses.append(pose)
        else:
            rejected.append((pose, reason))
    poses.sort(key=lambda p: math.hypot(p.x - robot.x, p.y - robot.y))
    return ScanPlan(poses, rejected)
