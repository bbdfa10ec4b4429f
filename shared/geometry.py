"""Plain geometric messages shared by every service: poses, oriented boxes, cylinders, walls.

Conventions (docs/design.md §1): metres in the world frame, yaw in degrees in messages.
"""

from __future__ import annotations

import math

import msgspec


class Pose2D(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """A base pose on the floor: x, y in metres, yaw in degrees."""

    x: float
    y: float
    yaw: float = 0.0


class Point3D(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """A point in the world frame; z is the altitude of an object's centre."""

    x: float
    y: float
    z: float


class Box(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """A furniture piece as an oriented box: centre, yaw (deg), l along its own x, w along its own y, top height h."""

    name: str
    x: float
    y: float
    yaw: float
    l: float
    w: float
    h: float

    def corners(self) -> list[tuple[float, float]]:
        """Footprint corners counter-clockwise, in world coordinates."""
        c, s = math.cos(math.radians(self.yaw)), math.sin(math.radians(self.yaw))
        hl, hw = self.l / 2.0, self.w / 2.0
        local = [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
        return [(self.x + c * u - s * v, self.y + s * u + c * v) for u, v in local]


class Cylinder(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """A round obstacle (a person, a bin, a table leg): centre and radius."""

    x: float
    y: float
    r: float


class Wall(msgspec.Struct, forbid_unknown_fields=True, frozen=True, array_like=True):
    """A wall segment between two floor points; encoded as [[x, y], [x, y]]."""

    a: tuple[float, float]
    b: tuple[float, float]


def wrap_deg(angle: float) -> float:
    """An angle in degrees wrapped to (-180, 180]."""
    a = math.fmod(angle, 360.0)
    if a <= -180.0:
        a += 360.0
    elif a > 180.0:
        a -= 360.0
    return a
