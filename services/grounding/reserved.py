"""Regions other robots are heading for, as obstacles to a robot's grounding (a fleet in one home): a robot may
stand anywhere in its reserved region R*, so another's base centre must keep out of R* grown by both bodies'
radii and the clearance between them. That grown shape itself is the obstacle (thesis eq. 4.6's distance to it),
as convex pieces of R* each grown by the margin (obstacles.py's Patch): no more is blocked than the margin needs,
so a second robot's region is not pushed further aside, towards the furniture, than the first's body requires.
A robot standing still is a disc of that margin round its base centre, as a person is (services/grounding/people.py)."""

from __future__ import annotations

import math

import shapely

from services.grounding.errors import BadScene
from services.grounding.obstacles import Capsule, Patch
from shared.messages.grounding import RESERVED_BY, STANDING_ROBOT, Reserved, Standing
from shared.outlines import outlines_region

Corners = tuple[tuple[float, float], ...]
COLLINEAR = 1e-12
"""A corner whose two edges' cross product is below this (m²) is on a straight line: no corner of a convex piece."""


def reserved_patches(reserved: list[Reserved]) -> list[Patch]:
    """The obstacles the other robots' reserved regions of a request are: each region's convex pieces grown by its
    margin; BadOutline for an outline that is no polygon, BadScene for a margin below 0 m."""
    patches = []
    for r in reserved:
        if not math.isfinite(r.margin) or r.margin < 0:
            raise BadScene(f"the region reserved by {r.robot!r} keeps a margin of 0 m or more")
        patches += region_patches(r.robot, outlines_region(r.parts, f"the region reserved by {r.robot!r}"), r.margin)
    return patches


def region_patches(robot: str, region: shapely.Geometry, margin: float) -> list[Patch]:
    """The obstacle robot `robot`'s reserved `region` is: its convex pieces, each grown by `margin`."""
    return [Patch(f"{RESERVED_BY}{robot}", piece, margin) for piece in convex_pieces(region)]


def convex_pieces(region: shapely.Geometry) -> list[Corners]:
    """Convex pieces whose union is `region` (a polygon or multipolygon, holes filled: a reserved outline has none),
    each counter-clockwise with no collinear corner: its constrained Delaunay triangles, neighbours merged while
    the merge stays convex (Hertel and Mehlhorn's greedy rule), so a near-convex region is a handful of pieces."""
    pieces: dict[int, Corners] = {}
    for polygon in shapely.get_parts(region):
        for triangle in shapely.get_parts(shapely.constrained_delaunay_triangles(shapely.Polygon(polygon.exterior))):
            pieces[len(pieces)] = _ccw(tuple((float(x), float(y)) for x, y in triangle.exterior.coords[:-1]))
    owner = {edge: i for i, corners in pieces.items() for edge in _edges(corners)}
    merged = True
    while merged:
        merged = False
        for i in list(pieces):
            for a, b in _edges(pieces.get(i, ())):
                j = owner.get((b, a))
                joined = _joined(pieces[i], pieces[j], a, b) if j is not None else ()
                if j is not None and len(set(joined)) == len(joined) and _convex(joined):
                    for edge in (*_edges(pieces[i]), *_edges(pieces.pop(j))):
                        owner.pop(edge, None)
                    pieces[i] = joined
                    owner.update({edge: i for edge in _edges(joined)})
                    merged = True
                    break
    return [_without_collinear(corners) for corners in pieces.values()]


def _edges(corners: Corners) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    return [(corners[k], corners[(k + 1) % len(corners)]) for k in range(len(corners))]


def _ccw(corners: Corners) -> Corners:
    area2 = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in _edges(corners))
    return corners if area2 > 0 else corners[::-1]


def _joined(p: Corners, q: Corners, a: tuple[float, float], b: tuple[float, float]) -> Corners:
    """The union of CCW pieces p (with edge a->b) and q (with edge b->a), as one CCW ring: p from b round to a, then
    q's corners strictly between a and b."""
    i, k = p.index(b), q.index(a)
    p_round = p[i:] + p[:i]  # b ... a
    q_round = q[k:] + q[:k]  # a ... b
    return p_round + q_round[1:-1]


def _turns(corners: Corners) -> list[float]:
    """The cross product at each corner of its incoming and outgoing edges (> 0: a left turn)."""
    n = len(corners)
    out = []
    for k in range(n):
        (x0, y0), (x1, y1), (x2, y2) = corners[k - 1], corners[k], corners[(k + 1) % n]
        out.append((x1 - x0) * (y2 - y1) - (y1 - y0) * (x2 - x1))
    return out


def _convex(corners: Corners) -> bool:
    return all(t >= -COLLINEAR for t in _turns(corners))


def _without_collinear(corners: Corners) -> Corners:
    return tuple(c for c, t in zip(corners, _turns(corners), strict=True) if t > COLLINEAR)


def standing_discs(standing: list[Standing]) -> list[Capsule]:
    """The obstacles the other robots standing still are, a disc of its margin round each; BadScene for a margin
    below 0 m."""
    if any(s.margin < 0 for s in standing):
        raise BadScene("a standing robot keeps a margin of 0 m or more")
    return [Capsule(f"{STANDING_ROBOT}{s.robot}", (s.x, s.y), (s.x, s.y), s.margin) for s in standing]
