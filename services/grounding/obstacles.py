"""Obstacles and their fuzzy constraints C_i(l) = clip(dist(l, footprint_i) / d_max, 0, 1) (thesis §4.2.1, eq. 4.6).

Every obstacle is a convex core plus a radius: a box is its footprint (4 corners, radius 0), a cylinder
its centre (1 point, radius r), a moving person the segment they may sweep (2 points, radius r; people.py),
a region another robot may stand anywhere in a convex piece of it grown by the margin (3+ points, radius r;
reserved.py), a wall its segment (2 points, radius 0). Distances are exact. A footprint
grown by g is built directly as the Minkowski sum of the core with a disc: exact straight edges and
arcs replaced by tangent segments, so the polygon contains the true grown shape and every polygon cut
set lies inside the true one.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry.base import BaseGeometry

from shared.geometry import Box, Cylinder, Wall

ARC_STEP = math.pi / 32
CIRCLE_SIDES = 128
EMPTY = shapely.Polygon()
EDGE_SETS_KEPT = 256
"""How many sets of obstacles' segments an Obstacles keeps ready for clearances()."""


@functools.lru_cache(maxsize=4096)
def offset_template(pts: tuple[tuple[float, float], ...]) -> tuple[np.ndarray, np.ndarray]:
    """Base points B and directions U with offset(rho) = B + rho * U, for a convex CCW vertex list
    (cached: furniture rarely moves between requests).

    Around each vertex the arc between the normals of its two edges is replaced by segments tangent to
    it (steps of at most ARC_STEP); a single point gets a whole circle."""
    k = len(pts)
    if k == 1:
        arcs = [(pts[0], 0.0, 2 * math.pi, False)]
    else:
        normals = [math.atan2(-(pts[(i + 1) % k][0] - pts[i][0]), pts[(i + 1) % k][1] - pts[i][1]) for i in range(k)]
        arcs = [(pts[i], normals[i - 1], (normals[i] - normals[i - 1]) % (2 * math.pi) or 2 * math.pi, True) for i in range(k)]
    base: list[tuple[float, float]] = []
    dirs: list[tuple[float, float]] = []
    for vertex, start, sweep, tangent_ends in arcs:
        n = max(1, math.ceil(sweep / ARC_STEP - 1e-9))
        step = sweep / n
        scale = 1.0 / math.cos(step / 2)
        corner = [(start + (j + 0.5) * step, scale) for j in range(n)]
        if tangent_ends:
            corner = [(start, 1.0)] + corner + [(start + sweep, 1.0)]
        base += [vertex] * len(corner)
        dirs += [(f * math.cos(a), f * math.sin(a)) for a, f in corner]
    return np.array(base), np.array(dirs)


def _core_segments(cores: Sequence[tuple[tuple[float, float], ...]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every core as segments (start, direction, owner index): a box's four edges, a segment, a point as a
    segment of length 0."""
    starts, dirs, owners = [], [], []
    for i, pts in enumerate(cores):
        k = len(pts)
        sides = [(pts[0], pts[0])] if k == 1 else [(pts[0], pts[1])] if k == 2 else [(pts[j], pts[(j + 1) % k]) for j in range(k)]
        for (ax, ay), (bx, by) in sides:
            starts.append((ax, ay))
            dirs.append((bx - ax, by - ay))
            owners.append(i)
    return np.array(starts).reshape(-1, 2), np.array(dirs).reshape(-1, 2), np.array(owners, dtype=int)


@dataclass(frozen=True)
class Capsule:
    """A moving obstacle's footprint: the points within r of the segment a-b (a disc when a == b)."""

    name: str
    a: tuple[float, float]
    b: tuple[float, float]
    r: float

    def core(self) -> tuple[tuple[float, float], ...]:
        """Its core: one point, or the segment's two ends."""
        return (self.a,) if math.dist(self.a, self.b) < 1e-9 else (self.a, self.b)


@dataclass(frozen=True)
class Patch:
    """A convex piece of an area grown by r: its corners counter-clockwise, none collinear (a piece of a region
    another robot may stand anywhere in; reserved.py)."""

    name: str
    corners: tuple[tuple[float, float], ...]
    r: float

    def core(self) -> tuple[tuple[float, float], ...]:
        """Its core: the piece's corners."""
        return self.corners


class Obstacles:
    """The obstacles of a scene, spatially indexed, with exact clearances and grown footprints."""

    def __init__(self, boxes: Sequence[Box], cylinders: Sequence[Cylinder] = (), walls: Sequence[Wall] = (),
                 moving: Sequence[Capsule | Patch] = ()) -> None:
        self.names: list[str] = [b.name for b in boxes]
        self.names += [f"cylinder{i}" for i in range(len(cylinders))]
        self.names += [c.name for c in moving]
        self.names += [f"wall{i}" for i in range(len(walls))]
        corners: list[tuple[tuple[float, float], ...]] = [tuple(b.corners()) for b in boxes]
        centres: list[tuple[tuple[float, float], ...]] = [((float(c.x), float(c.y)),) for c in cylinders]
        sweeps: list[tuple[tuple[float, float], ...]] = [c.core() for c in moving]
        segments = [((float(w.a[0]), float(w.a[1])), (float(w.b[0]), float(w.b[1]))) for w in walls]
        self.walls: tuple[tuple[tuple[float, float], tuple[float, float]], ...] = tuple(segments)
        self.first_wall = len(boxes) + len(cylinders) + len(moving)
        self.vertex_lists: list[tuple[tuple[float, float], ...]] = [*corners, *centres, *sweeps, *segments]
        self.cores = np.concatenate([  # built in bulk: one call per kind
            shapely.polygons(np.array(corners).reshape(-1, 4, 2)),
            shapely.points(np.array(centres).reshape(-1, 2)),
            np.array([shapely.Point(s[0]) if len(s) == 1 else shapely.LineString(s) if len(s) == 2 else shapely.Polygon(s)
                      for s in sweeps], dtype=object),
            shapely.linestrings(np.array(segments).reshape(-1, 2, 2)),
        ])
        self.radii = np.array([0.0] * len(boxes) + [c.r for c in cylinders] + [c.r for c in moving] + [0.0] * len(walls))
        self.max_radius = float(self.radii.max()) if len(self.radii) else 0.0
        self.tree = STRtree(self.cores)
        self._segments = _core_segments(self.vertex_lists)
        self._edges: dict[bytes, tuple[np.ndarray, ...]] = {}

    def __len__(self) -> int:
        return len(self.names)

    def near(self, geom: BaseGeometry, within: float) -> np.ndarray:
        """Indices of obstacles closer than `within` to `geom` (footprint distance)."""
        xmin, ymin, xmax, ymax = geom.bounds
        reach = within + self.max_radius
        idx = self.tree.query(shapely.box(xmin - reach, ymin - reach, xmax + reach, ymax + reach))  # the exact test is below
        if len(idx) == 0:
            return idx
        gaps = shapely.distance(self.cores[idx], geom) - self.radii[idx]
        return np.sort(idx[gaps < within])

    def clearance(self, x: float, y: float, idx: np.ndarray | None = None) -> float:
        """Distance from (x, y) to the nearest footprint (of `idx`, default all): 0 inside one, inf if none."""
        cores, radii = (self.cores, self.radii) if idx is None else (self.cores[idx], self.radii[idx])
        if len(cores) == 0:
            return math.inf
        gaps = shapely.distance(cores, shapely.Point(x, y)) - radii
        return max(0.0, float(gaps.min()))

    def clearances(self, xs: np.ndarray, ys: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Distances from each point (xs[k], ys[k]) to the nearest footprint of `idx` (which is not empty), in numpy:
        to the cores' edges (a point's or a segment's own), less the radius, 0 inside a box's footprint."""
        return np.maximum(self.distances(xs, ys, idx).min(axis=0), 0.0)

    def distances(self, xs: np.ndarray, ys: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Per obstacle of `idx` (a row each, in order), each point's distance to its footprint: 0 inside a box's,
        below 0 inside a disc's, a capsule's or a patch's (the core's distance less the radius, the core's distance 0
        inside it: convex in the point either way)."""
        a, u, length2, first, radii, box = self._edges_of(idx)
        ux, uy = u[:, :1], u[:, 1:]
        px, py = xs[None, :] - a[:, :1], ys[None, :] - a[:, 1:]
        f, fx = px * ux, py * uy  # four arrays of segments x points, each step in place: such arrays are fresh memory
        f += fx
        f /= length2
        np.clip(f, 0.0, 1.0, out=f)
        np.multiply(f, ux, out=fx)
        np.subtract(px, fx, out=fx)
        f *= uy
        np.subtract(py, f, out=f)
        gap = np.minimum.reduceat(np.hypot(fx, f, out=f), first, axis=0)
        gap -= radii
        if box.any():
            np.multiply(uy, px, out=fx)
            cross = np.multiply(ux, py, out=px)
            cross -= fx
            inside = np.logical_and.reduceat(cross >= 0, first, axis=0) | np.logical_and.reduceat(cross <= 0, first, axis=0)
            gap[box] = np.where(inside[box], -radii[box], gap[box])
        return gap

    def _edges_of(self, idx: np.ndarray) -> tuple[np.ndarray, ...]:
        """The core segments of the obstacles `idx` as clearances() takes them (start, direction, squared length,
        where each obstacle's run starts, its radius, whether it is a box), kept per set of obstacles: a scene's
        groundings ask for the same sets again and again."""
        key = np.asarray(idx, dtype=int).tobytes()
        if key not in self._edges:
            if len(self._edges) >= EDGE_SETS_KEPT:
                self._edges.clear()
            a, u, owner = self._segments
            pick = np.isin(owner, idx)
            a, u, owner = a[pick], u[pick], owner[pick]
            length2 = np.maximum((u * u).sum(axis=1), 1e-300)[:, None]
            first = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])  # owners come in runs, in order
            box = np.diff(np.r_[first, len(owner)]) > 2  # a box or patch: inside when on the inner side of every edge
            self._edges[key] = (a, u, length2, first, self.radii[owner[first]][:, None], box)
        return self._edges[key]

    def constraint(self, x: float, y: float, d_max: float) -> float:
        """C~(l) = min_i C_i(l): 0 on a footprint, rising linearly to 1 at d_max from every footprint."""
        return min(1.0, self.clearance(x, y) / d_max)

    def grown(self, idx: np.ndarray, by: float, clip: tuple[float, float, float, float]) -> BaseGeometry:
        """Union of the footprints `idx` grown by `by` metres, clipped to the box `clip` (xmin, ymin, xmax, ymax):
        what the cut set at lambda = by / d_max excludes there."""
        return self.growth(idx).grown(by, clip, np.ones(len(idx), dtype=bool))

    def growth(self, idx: np.ndarray) -> Growth:
        """The offset templates of the footprints `idx`, ready to be grown by any amount."""
        return Growth([self.vertex_lists[i] for i in idx], self.radii[idx])


class Growth:
    """Footprints as offset templates (offset_template) laid end to end, so that growing them all by g is one
    numpy expression: what grounding does at every level of its bisection on the same obstacles."""

    def __init__(self, cores: Sequence[tuple[tuple[float, float], ...]], radii: np.ndarray) -> None:
        templates = [offset_template(core) for core in cores]
        sizes = np.array([len(b) for b, _ in templates], dtype=int)
        self.base = np.concatenate([b for b, _ in templates]) if templates else np.zeros((0, 2))
        self.dirs = np.concatenate([u for _, u in templates]) if templates else np.zeros((0, 2))
        self.owner = np.repeat(np.arange(len(cores)), sizes)
        self.radii = np.asarray(radii, dtype=float)
        self.areal = np.array([len(core) > 2 for core in cores], dtype=bool)
        """Which are boxes: a bare point or wall (radius 0) grown by nothing excludes no area."""

    def grown(self, by: float, clip: tuple[float, float, float, float], pick: np.ndarray) -> BaseGeometry:
        """Union of the footprints `pick` (a mask) grown by `by` metres, clipped to the box `clip`."""
        rho = self.radii + by
        kept = pick & (self.areal | (rho > 1e-9))
        if not kept.any():
            return EMPTY
        at = kept[self.owner]
        ring = np.cumsum(kept)[self.owner[at]] - 1  # the kept footprints numbered 0, 1, ... in order
        coords = self.base[at] + rho[self.owner[at]][:, None] * self.dirs[at]
        rings = shapely.linearrings(coords, indices=ring)
        return shapely.union_all(shapely.clip_by_rect(shapely.polygons(rings), *clip))


@functools.lru_cache(maxsize=1024)
def annulus(cx: float, cy: float, r_in: float, r_out: float) -> BaseGeometry:
    """Polygon inside the true annulus r_in <= d <= r_out: inscribed outer circle, circumscribed hole (cached)."""
    angles = np.linspace(0.0, 2 * math.pi, CIRCLE_SIDES, endpoint=False)
    unit = np.column_stack([np.cos(angles), np.sin(angles)])
    shell = np.array([cx, cy]) + r_out * unit
    if r_in <= 0:
        return shapely.Polygon(shell)
    hole_radius = r_in / math.cos(math.pi / CIRCLE_SIDES)
    if hole_radius >= r_out:
        return EMPTY
    return shapely.Polygon(shell, [np.array([cx, cy]) + hole_radius * unit[::-1]])
