"""The Fuzzy Reachability Space: R(x, y, theta) = min(C(d), O(dtheta)) around an object (thesis Ch. 3; docs/design.md §2.1)."""

from __future__ import annotations

import math

from shared.geometry import wrap_deg
from shared.profile import Layer, RobotProfile


def closeness(d: float, layer: Layer) -> float:
    """C(d): the trapezoid membership of "close", 1 on the plateau, 0 beyond the support."""
    off = abs(d - layer.r_c)
    if off <= layer.plateau:
        return 1.0
    if off >= layer.support:
        return 0.0
    return (layer.support - off) / (layer.support - layer.plateau)


def facing(dtheta_deg: float, profile: RobotProfile) -> float:
    """O(dtheta): the triangular membership of "facing", 1 at 0 and 0 at the orientation tolerance."""
    return max(0.0, 1.0 - abs(wrap_deg(dtheta_deg)) / profile.orientation_tolerance_deg)


def working_heading(x: float, y: float, ox: float, oy: float, profile: RobotProfile) -> float:
    """The base heading (deg) that puts the working direction on the object: bearing + working direction."""
    return wrap_deg(math.degrees(math.atan2(oy - y, ox - x)) + profile.working_direction_deg)


def reachability(x: float, y: float, yaw_deg: float, ox: float, oy: float, layer: Layer, profile: RobotProfile) -> float:
    """R(x, y, theta) for an object at (ox, oy) in `layer`."""
    d = math.hypot(x - ox, y - oy)
    return min(closeness(d, layer), facing(yaw_deg - working_heading(x, y, ox, oy, profile), profile))
