"""The optimal base pose under fuzzy constraints (thesis §4.1–4.2, Theorem 4.2, eq. 4.30; docs/design.md §2.3).

Candidate locations are ordered by "depth" t, the largest t with l in
    S(t) = {l in W : r_in + e <= d(l) <= r_out - e,  D(l) >= t,  dist(l, W's edge) >= e},   e = max(0, t - d_max),
d being the distance to the object, D the distance to the nearest footprint and W the walls' domain
(walls.py). For t <= d_max, S(t) is the plateau ring P_R cut at lambda = t / d_max; beyond, it is
F = P_R ∩ C_1 ∩ W eroded by t - d_max. So the deepest t* gives c* =
min(1, t* / d_max) and, when c* = 1, p*'s clearance in F (its maximum inscribed circle). Ties (within
TIE metres of t*) go to the location of S(t* - TIE) nearest the robot, found exactly: S(t)'s boundary
lies on the ring circles, circles around the obstacles' vertices, their moved edges and the walls'
domain edges, so the nearest critical point (critical.py) that passes an exact membership test is it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from services.grounding.critical import critical_points
from services.grounding.cutsets import CutSets
from services.grounding.errors import NoCollisionFreePose
from services.grounding.frs import working_heading
from services.grounding.obstacles import ARC_STEP, EMPTY, annulus
from shared.profile import RobotProfile

TIE = 1e-3
BISECTION_TOL = 2.5e-4
CHUNK = 64
EPS = 1e-9
SHRINK = math.cos(ARC_STEP / 2)
"""A grown polygon lies within its true offset grown by 1 / SHRINK (obstacles.offset_template)."""
MARGIN = 1e-6


@dataclass(frozen=True)
class OptimalPose:
    """p* with its heading (deg), the best constraint value c* on P_R and c = C~(p*)."""

    x: float
    y: float
    yaw: float
    c_star: float
    c: float


def _inscribed_radius(area: BaseGeometry, cap: float) -> float:
    """Radius (to TIE / 4, at most cap) of the largest circle inside `area`: the deepest erosion left non-empty."""
    tol = TIE / 4
    if not area.buffer(-(cap - tol), quad_segs=8).is_empty:
        return cap
    lo, hi = 0.0, cap
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if area.buffer(-mid, quad_segs=8).is_empty:
            hi = mid
        else:
            lo = mid
    return lo


class CutLevels:
    """Whether the cut set `ring` ∩ C_lambda (lambda = t / d_max) is empty, tested on its polygon only where the polygons
    already computed leave it open, so that the bisection for t* takes the very steps it would take testing each.

    A non-empty polygon A = S(t) proves two things with D_i, the distance to footprint i (convex in the point):
    S(t') is empty for t' above max over A's parts of min_i max_{v in part} D_i(v) (a convex function peaks at a vertex
    of a polygon, so no point of A, nor of S(t') within it, is that far from every footprint); and S(t') is not
    empty for t' below SHRINK D(v) - (1 - SHRINK) r_max at a vertex v of A (D = min_i D_i, r_max the largest core
    radius): the polygons grown by t' lie within (r_i + t') / SHRINK of their cores (obstacles.offset_template), so
    v, in the ring, lies outside all of them. MARGIN keeps both clear of rounding.

    The grown polygons are nested (a core plus a polygon scaled by r_i + t), so S(t') for t' above a level known
    non-empty is that level's polygon less the footprints grown by t': a smaller polygon, among the footprints that
    reach its bounding box, than the whole ring."""

    def __init__(self, cuts: CutSets, ring: BaseGeometry) -> None:
        self.cuts, self.ring = cuts, ring
        self.below, self.above = -math.inf, math.inf
        self.highest: tuple[float, BaseGeometry] | None = None
        """The highest level known non-empty and its polygon."""
        self.r_max = float(cuts.obstacles.radii[cuts.idx].max())
        self._seed()

    def _seed(self) -> None:
        """Bounds from D sampled on the ring (CutSets.samples) before any polygon: no point of the ring is farther from
        every footprint than the best sample plus the samples' gap (D is 1-Lipschitz), and a sample inside the ring
        polygon is a point of S(t) below the same level as a polygon's vertex would be (_learn)."""
        samples = self.cuts.samples
        self.above = float(samples.clear.max()) + samples.gap + MARGIN
        middle = samples.on_middle_circle  # the others lie on the polygon's edge or in its hole, never inside
        inside = shapely.contains_xy(self.ring, samples.xs[middle], samples.ys[middle])
        if inside.any():
            self._below(float(samples.clear[middle][inside].max()))

    def empty(self, t: float) -> bool:
        """Whether S(t) (t <= d_max) is empty."""
        if t < self.below:
            return False
        if t > self.above:
            return True
        if self.highest is not None and t <= self.highest[0]:
            return False
        area = self.cuts.cut(self.ring, t) if self.highest is None else self.cuts.cut_inside(self.highest[1], t)
        if area.is_empty:
            return True
        self.highest = (t, area)
        self._learn(area)
        return False

    def _learn(self, area: BaseGeometry) -> None:
        """Narrow the levels left open by what the non-empty polygon `area` proves."""
        xy, part = shapely.get_coordinates(shapely.get_parts(area), return_index=True)
        d = self.cuts.obstacles.distances(xy[:, 0], xy[:, 1], self.cuts.idx)
        starts = np.flatnonzero(np.r_[True, part[1:] != part[:-1]])
        self.above = min(self.above, float(np.maximum.reduceat(d, starts, axis=1).min(axis=0).max()) + MARGIN)
        self._below(float(d.min(axis=0).max()))

    def _below(self, deepest: float) -> None:
        """Levels under which S(t) is not empty, from a point of the ring `deepest` from every footprint."""
        self.below = max(self.below, SHRINK * (deepest - MARGIN) - (1.0 - SHRINK) * self.r_max - MARGIN)


class DepthSets:
    """The sets S(t) of one object's plateau ring among its cut sets, held to the walls' domain."""

    def __init__(self, cuts: CutSets) -> None:
        self.cuts = cuts
        self.layer = cuts.layer
        self.d_max = cuts.d_max
        self.ring = cuts.within(self.layer.r_in, self.layer.r_out)
        self.vertices, self.edges = _obstacle_curves(cuts)
        self.domain_edges = np.zeros((0, 4)) if cuts.domain is None else cuts.domain.edges

    def radii(self, t: float) -> tuple[float, float]:
        """Distance band (a, b) to the object that S(t) keeps."""
        e = max(0.0, t - self.d_max)
        return self.layer.r_in + e, self.layer.r_out - e

    def members(self, xs: np.ndarray, ys: np.ndarray, t: float) -> np.ndarray:
        """Exact membership of the points (xs[k], ys[k]) in S(t), to EPS."""
        a, b = self.radii(t)
        d = np.hypot(xs - self.cuts.ox, ys - self.cuts.oy)
        inside = (d >= a - EPS) & (d <= b + EPS)
        if len(self.cuts.idx) and inside.any():
            inside[inside] = self.cuts.obstacles.clearances(xs[inside], ys[inside], self.cuts.idx) >= t - EPS
        if self.cuts.domain is not None and inside.any():
            pts = shapely.points(xs[inside], ys[inside])
            ok = shapely.distance(self.cuts.domain.area, pts) <= EPS
            e = t - self.d_max
            if e > 0:
                ok &= shapely.distance(self.cuts.domain.boundary, pts) >= e - EPS
            inside[inside] = ok
        return inside

    def curves(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Circles (cx, cy, R) and lines (px, py, ux, uy) holding every piece of S(t)'s boundary."""
        a, b = self.radii(t)
        ring = [(self.cuts.ox, self.cuts.oy, a), (self.cuts.ox, self.cuts.oy, b)]
        circles = [np.array(ring), self.vertices + np.array([0.0, 0.0, t])]
        lines = [self.edges[:, :4] + np.column_stack([t * self.edges[:, 4:6], np.zeros((len(self.edges), 2))])]
        e = t - self.d_max
        if len(self.domain_edges) and e > 0:
            ends = self.domain_edges[:, :2]
            circles.append(np.column_stack([ends, np.full(len(ends), e)]))
            normal = np.column_stack([-self.domain_edges[:, 3], self.domain_edges[:, 2]]) * e
            zeros = np.zeros_like(normal)
            lines += [self.domain_edges + np.hstack([normal, zeros]), self.domain_edges - np.hstack([normal, zeros])]
        elif len(self.domain_edges):
            lines.append(self.domain_edges)
        return _meeting_band(np.concatenate(circles), np.concatenate(lines), self.cuts.ox, self.cuts.oy, a, b)

    def ties(self) -> tuple[float, float]:
        """t* and the tie level t_tie = t* - TIE (not below d_max when c* = 1, nor below t* / 2)."""
        if self.ring.is_empty:
            hiding = ", ".join(self.cuts.hiding(annulus(self.cuts.ox, self.cuts.oy, self.layer.r_in, self.layer.r_out)))
            raise NoCollisionFreePose(
                f"no base pose on the robot's side of the walls: the plateau ring around ({self.cuts.ox:g}, "
                f"{self.cuts.oy:g}) lies outside the robot's part of the map or behind walls ({hiding or 'none'})"
            )
        known = CutLevels(self.cuts, self.ring) if len(self.cuts.idx) else None
        full = EMPTY if known is not None and self.d_max > known.above else self.cuts.cut(self.ring, self.d_max)
        if not full.is_empty:  # c* = 1: t* is d_max plus the clearance of p* in F
            t_star = self.d_max + _inscribed_radius(full, self.layer.plateau)
            return t_star, max(self.d_max, t_star - TIE)
        assert known is not None  # with no obstacle near, the whole ring is F
        if known.empty(0.0):
            names = ", ".join(self.cuts.obstacles.names[i] for i in self.cuts.idx)
            raise NoCollisionFreePose(
                f"no collision-free base pose: the plateau ring {self.layer.r_in:.3f}-{self.layer.r_out:.3f} m "
                f"around ({self.cuts.ox:g}, {self.cuts.oy:g}) lies on obstacles ({names}); best constraint value 0"
            )
        lo, hi = self.bracket()
        if known.empty(lo):
            lo = 0.0
        while hi - lo > BISECTION_TOL:
            mid = 0.5 * (lo + hi)
            if known.empty(mid):
                hi = mid
            else:
                lo = mid
        return lo, max(lo - TIE, lo / 2)

    def bracket(self) -> tuple[float, float]:
        """Bounds on t* < d_max from D sampled on three circles of the ring (CutSets.ring_clearance); the lower bound backs
        off by the polygons' tolerance so that S(lo) is non-empty."""
        best_seen, best, gap = self.cuts.ring_clearance
        return max(0.0, best_seen - TIE), min(self.d_max, best + gap)

    def nearest(self, t: float, rx: float, ry: float) -> tuple[float, float]:
        """The point of S(t) nearest to the robot at (rx, ry), among the critical points of its boundary."""
        pts = critical_points(*self.curves(t), rx, ry)
        a, b = self.radii(t)
        d = np.hypot(pts[:, 0] - self.cuts.ox, pts[:, 1] - self.cuts.oy)
        pts = pts[(d >= a - EPS) & (d <= b + EPS)]
        pts = pts[np.argsort(np.hypot(pts[:, 0] - rx, pts[:, 1] - ry), kind="stable")]
        for start in range(0, len(pts), CHUNK):
            chunk = pts[start:start + CHUNK]
            hit = np.flatnonzero(self.members(chunk[:, 0], chunk[:, 1], t))
            if len(hit):
                return float(chunk[hit[0], 0]), float(chunk[hit[0], 1])
        raise AssertionError(f"S({t:g}) has no critical point although its polygon is not empty")


def _meeting_band(
    circles: np.ndarray, lines: np.ndarray, ox: float, oy: float, a: float, b: float
) -> tuple[np.ndarray, np.ndarray]:
    """The circles and lines that come within the band a <= d <= b around (ox, oy): only they bound S(t)."""
    d = np.hypot(circles[:, 0] - ox, circles[:, 1] - oy)
    circles = circles[(d - circles[:, 2] <= b + EPS) & (d + circles[:, 2] >= a - EPS)]
    offset = np.abs((ox - lines[:, 0]) * lines[:, 3] - (oy - lines[:, 1]) * lines[:, 2])
    return circles, lines[offset <= b + EPS]


def _obstacle_curves(cuts: CutSets) -> tuple[np.ndarray, np.ndarray]:
    """The near obstacles' vertices (x, y, core radius) and outward edge lines (px, py, ux, uy, nx, ny):
    a footprint grown by g is bounded by circles of radius radius + g at its vertices and by its edges
    moved g along n."""
    obstacles = cuts.obstacles
    vertices, edges = [], []
    for i in cuts.idx:
        pts = obstacles.vertex_lists[i]
        vertices += [(x, y, obstacles.radii[i]) for x, y in pts]
        if len(pts) == 2:  # a wall: both faces
            sides = [(pts[0], pts[1]), (pts[1], pts[0])]
        else:  # a CCW footprint (none for a cylinder's single centre)
            sides = [(pts[k], pts[(k + 1) % len(pts)]) for k in range(len(pts) if len(pts) > 2 else 0)]
        for (px, py), (qx, qy) in sides:
            length = math.hypot(qx - px, qy - py)
            ux, uy = (qx - px) / length, (qy - py) / length
            edges.append((px + uy * obstacles.radii[i], py - ux * obstacles.radii[i], ux, uy, uy, -ux))
    return np.array(vertices).reshape(-1, 3), np.array(edges).reshape(-1, 6)


def optimal_pose(cuts: CutSets, profile: RobotProfile, robot_xy: tuple[float, float]) -> OptimalPose:
    """p* for the object of `cuts`, the robot standing at robot_xy."""
    sets = DepthSets(cuts)
    t_star, t_tie = sets.ties()
    x, y = sets.nearest(t_tie, *robot_xy)
    c = cuts.obstacles.constraint(x, y, cuts.d_max)
    yaw = working_heading(x, y, cuts.ox, cuts.oy, profile)
    c_star = max(min(1.0, t_star / cuts.d_max), c)  # p* lies on P_R, so the maximum is at least C~(p*)
    return OptimalPose(float(x), float(y), yaw, c_star, c)
