"""Plain geometric messages shared by every service: poses, oriented boxes, cylinders, walls.

Conventions (docs/design.md §1): metres in the world frame, yaw in degrees in messages.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import msgspec


class Pose2D(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A base pose on the floor: x, y in metres, yaw in degrees."""

    x: float
    y: float
    yaw: float = 0.0


class Point3D(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A point in the world frame; z is the altitude of an object's centre."""

    x: float
    y: float
    z: float


class Box(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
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


class Point2(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A point on the floor plan (a vertex of a polygon or a path), metres."""

    x: float
    y: float

    @staticmethod
    def of(points: Iterable[Sequence[float]]) -> list[Point2]:
        """Points from (x, y) pairs."""
        return [Point2(float(x), float(y)) for x, y in points]

    @staticmethod
    def pairs(points: Iterable[Point2]) -> list[tuple[float, float]]:
        """(x, y) pairs from points, as shapely and the geometry code take them."""
        return [(p.x, p.y) for p in points]


class Outline(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A polygon's outline, its corners in order and not repeated: an object round the list, so that Foxglove, which
    shows no list directly inside a list, can show a list of outlines."""

    points: list[Point2]


class Cylinder(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A round obstacle (a person, a bin, a table leg): centre and radius."""

    x: float
    y: float
    r: float


class Wall(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A wall segment between two floor points; encoded as {"a": [x, y], "b": [x, y]}."""

    a: tuple[float, float]
    b: tuple[float, float]


def mean_point(points: Sequence[Point3D]) -> Point3D:
    """The mean of independent detections of one object that has not moved (a better estimate than any one)."""
    n = len(points)
    return Point3D(sum(q.x for q in points) / n, sum(q.y for q in points) / n, sum(q.z for q in points) / n)


def wrap_deg(angle: float) -> float:
    """An angle in degrees wrapped to (-180, 180]."""
    a = math.fmod(angle, 360.0)
    if a <= -180.0:
        a += 360.0
    elif a > 180.0:
        a -= 360.0
    return a
