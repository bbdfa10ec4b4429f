"""From a grounded base region to a navigation goal: the part of the region holding p* (else its largest),
entered facing the object with the robot's working direction. Shared by the coordinator and the trials."""

from __future__ import annotations

import shapely

from shared.geometry import Point2, Pose2D
from shared.messages.sim import RegionGoal


def region_goal(region: shapely.Geometry, pose: Pose2D, face: tuple[float, float], working_direction_deg: float) -> RegionGoal:
    """The RegionGoal of `region` (a polygon or multipolygon) for optimal pose `pose` facing `face`."""
    parts = [p for p in shapely.get_parts(region) if isinstance(p, shapely.Polygon) and not p.is_empty]
    part = next((p for p in parts if p.covers(shapely.Point(pose.x, pose.y))), max(parts, key=lambda p: p.area))
    return RegionGoal(Point2.of(part.exterior.coords[:-1]), face=(float(face[0]), float(face[1])), working_direction_deg=working_direction_deg)
