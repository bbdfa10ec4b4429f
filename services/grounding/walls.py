"""Where walls let a base stand: the robot's side of the wall outlines, and what the object sees past the walls.

Walls enclose free space. A base location must see the object: the arm reaches along the segment from
base to object, which no wall may cross. That keeps the base on the object's side of every wall, also
of walls with doorways, which close no outline. The closed outlines the walls form (after noding, so
T-junctions count) split the floor into faces; when the robot stands in one, the object must be in it
too (else no base location is on the robot's side); a robot in no face (outside the map, or walls that
close nothing) is held only by what the object sees. Every boundary here is straight: walls, rays from
the object through wall ends, clip box edges.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

Segment = tuple[tuple[float, float], tuple[float, float]]
SHADOW_STEP = math.pi / 4


@functools.lru_cache(maxsize=64)
def faces(segments: tuple[Segment, ...]) -> tuple[BaseGeometry, ...]:
    """The faces the wall segments enclose, noded so that walls meeting mid-segment close outlines (cached)."""
    if not segments:
        return ()
    noded = shapely.node(shapely.MultiLineString([list(s) for s in segments]))
    return tuple(shapely.get_parts(shapely.polygonize(shapely.get_parts(noded))))


def robot_face(segments: tuple[Segment, ...], robot: tuple[float, float]) -> BaseGeometry | None:
    """The face holding the robot, or None if it stands in none."""
    for face in faces(segments):
        if face.covers(shapely.Point(robot)):
            return face
    return None


def shadow(ox: float, oy: float, segment: Segment, radius: float) -> BaseGeometry:
    """Points within `radius` of (ox, oy) that the segment (inside that radius) hides from it. Wall
    ends map to the same far points for every wall, so neighbouring shadows share their rays exactly."""
    (ax, ay), (bx, by) = segment
    ta, tb = math.atan2(ay - oy, ax - ox), math.atan2(by - oy, bx - ox)
    sweep = (tb - ta) % (2 * math.pi)
    if sweep > math.pi:
        (ax, ay), (bx, by), ta, sweep = (bx, by), (ax, ay), tb, 2 * math.pi - sweep
    if sweep < 1e-12 or sweep > math.pi - 1e-12:
        return shapely.Polygon()  # the object is in line with the wall: it hides no area
    far = radius / math.cos(SHADOW_STEP / 2)

    def beyond(x: float, y: float) -> tuple[float, float]:
        norm = math.hypot(x - ox, y - oy)
        return ox + far * (x - ox) / norm, oy + far * (y - oy) / norm

    n = math.ceil(sweep / SHADOW_STEP)
    arc = [(ox + far * math.cos(ta + sweep * k / n), oy + far * math.sin(ta + sweep * k / n)) for k in range(1, n)]
    return shapely.Polygon([(ax, ay), beyond(ax, ay), *arc, beyond(bx, by), (bx, by)])


@dataclass(frozen=True, eq=False)
class Domain:
    """Where a base may stand near one object: `area` within the clip box, and the walls hiding parts of it
    (compared by identity, so that per-domain work can be cached: `visible` hands back the same one)."""

    area: BaseGeometry
    hiding: list[tuple[int, BaseGeometry]]

    @functools.cached_property
    def boundary(self) -> BaseGeometry:
        """The outline of `area`."""
        return self.area.boundary

    @functools.cached_property
    def edges(self) -> np.ndarray:
        """Lines (px, py, ux, uy) through the edges of `area`, starting at their first vertex."""
        xy, ring = shapely.get_coordinates(shapely.get_parts(self.boundary), return_index=True)
        if len(xy) < 2:
            return np.zeros((0, 4))
        step = np.diff(xy, axis=0)
        length = np.hypot(step[:, 0], step[:, 1])
        keep = (ring[1:] == ring[:-1]) & (length > 0)  # no edge from one ring's last vertex to the next ring's first
        return np.column_stack([xy[:-1][keep], step[keep] / length[keep, None]])


NOWHERE = Domain(shapely.Polygon(), [])


def base_domain(
    segments: tuple[Segment, ...], robot: tuple[float, float], obj: tuple[float, float], half: float
) -> Domain | None:
    """What the object sees in the box of half-size `half` around it, empty if the robot's face does not
    hold the object; None if no wall matters there."""
    face = robot_face(segments, robot)
    if face is not None and not face.covers(shapely.Point(obj)):
        return NOWHERE
    return visible(segments, obj, half)


@functools.lru_cache(maxsize=256)
def visible(segments: tuple[Segment, ...], obj: tuple[float, float], half: float) -> Domain | None:
    """The part of the box of half-size `half` around the object that it sees past the walls; None if no
    wall crosses the box (cached: objects and walls rarely move between requests)."""
    ox, oy = obj
    near = shapely.box(ox - half, oy - half, ox + half, oy + half)
    hiding = []
    for i, segment in enumerate(segments):
        inside = shapely.clip_by_rect(shapely.LineString(segment), *near.bounds)  # the box is convex: one piece
        if not inside.is_empty and inside.length > 0:
            a, b = shapely.get_coordinates(inside)[[0, -1]]
            hidden = shadow(ox, oy, (tuple(a), tuple(b)), half * math.sqrt(2))
            if not hidden.is_empty:
                hiding.append((i, hidden))
    if not hiding:
        return None
    area = near.difference(shapely.union_all([h for _, h in hiding]))
    shapely.prepare(area)
    return Domain(area, hiding)
