"""The optimal base pose under fuzzy constraints (thesis 4.1-4.2, Theorem 4.2, eq. 4.30; SPEC 4.3).

Candidate locations are ordered by "depth" t, the largest t with l in
    S(t) = {l : r_in + e <= d(l) <= r_out - e,  D(l) >= t},   e = max(0, t - d_max),
d being the distance to the object and D the distance to the nearest footprint. For t <= d_max, S(t) is
the plateau ring P_R cut at lambda = t / d_max; beyond, it is F = P_R ∩ C_1 eroded by t - d_max (the
distance to F's boundary is min(d - r_in, r_out - d, D - d_max)). So the deepest t* gives c* =
min(1, t* / d_max) and, when c* = 1, p*'s clearance in F (its maximum inscribed circle). Ties (within
TIE metres of t*) go to the location nearest the robot, found exactly: the polygon's nearest point
competes with analytic candidates (the robot itself, the ring circles and the grown footprints towards
the robot) that pass an exact membership test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from services.grounding.cutsets import CutSets
from services.grounding.errors import NoCollisionFreePose
from services.grounding.frs import working_heading
from services.grounding.obstacles import annulus
from services.grounding.profile import RobotProfile

TIE = 1e-3
BISECTION_TOL = 2.5e-4
BRACKET_SAMPLES = 180
EPS = 1e-9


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


class DepthSets:
    """The sets S(t) of one object's plateau ring among its cut sets."""

    def __init__(self, cuts: CutSets) -> None:
        self.cuts = cuts
        self.layer = cuts.layer
        self.d_max = cuts.d_max
        self.ring = annulus(cuts.ox, cuts.oy, self.layer.r_in, self.layer.r_out)

    def radii(self, t: float) -> tuple[float, float]:
        """Distance band (a, b) to the object that S(t) keeps."""
        e = max(0.0, t - self.d_max)
        return self.layer.r_in + e, self.layer.r_out - e

    def contains(self, x: float, y: float, t: float) -> bool:
        """Exact membership of (x, y) in S(t), to EPS."""
        a, b = self.radii(t)
        d = math.hypot(x - self.cuts.ox, y - self.cuts.oy)
        return a - EPS <= d <= b + EPS and self.cuts.obstacles.clearance(x, y, self.cuts.idx) >= t - EPS

    def ties(self) -> tuple[float, float, BaseGeometry]:
        """t*, the tie level t_tie = t* - TIE (not below d_max when c* = 1, nor below t* / 2) and S(t_tie)."""
        full = self.cuts.cut(self.ring, self.d_max)
        if not full.is_empty:
            depth = _inscribed_radius(full, self.layer.plateau)
            if depth <= TIE:
                return self.d_max + depth, self.d_max, full
            core = full.buffer(-(depth - TIE), quad_segs=8)
            return self.d_max + depth, self.d_max + depth - TIE, core if not core.is_empty else full
        if self.cuts.cut(self.ring, 0.0).is_empty:
            names = ", ".join(self.cuts.obstacles.names[i] for i in self.cuts.idx)
            raise NoCollisionFreePose(
                f"no collision-free base pose: the plateau ring {self.layer.r_in:.3f}-{self.layer.r_out:.3f} m "
                f"around ({self.cuts.ox:g}, {self.cuts.oy:g}) lies on obstacles ({names}); best constraint value 0"
            )
        lo, hi = self.bracket()
        if self.cuts.cut(self.ring, lo).is_empty:
            lo = 0.0
        while hi - lo > BISECTION_TOL:
            mid = 0.5 * (lo + hi)
            if self.cuts.cut(self.ring, mid).is_empty:
                hi = mid
            else:
                lo = mid
        t_tie = max(lo - TIE, lo / 2)
        return lo, t_tie, self.cuts.cut(self.ring, t_tie)

    def bracket(self) -> tuple[float, float]:
        """Bounds on t* < d_max from D sampled on three circles of the ring: D is 1-Lipschitz, so the best
        sample is within `gap` (half the sample spacing, diagonally) of t*; the lower bound backs off by the
        polygons' tolerance so that S(lo) is non-empty."""
        radii = np.array([self.layer.r_in, self.layer.r_c, self.layer.r_out])
        angles = np.linspace(0.0, 2 * math.pi, BRACKET_SAMPLES, endpoint=False)
        xs = self.cuts.ox + np.outer(radii, np.cos(angles)).ravel()
        ys = self.cuts.oy + np.outer(radii, np.sin(angles)).ravel()
        best = float(self.cuts.obstacles.clearances(xs, ys, self.cuts.idx).max())
        gap = math.hypot(math.pi * self.layer.r_out / BRACKET_SAMPLES, self.layer.plateau / 2)
        return max(0.0, best - TIE), min(self.d_max, best + gap)

    def nearest(self, t: float, region: BaseGeometry, rx: float, ry: float) -> tuple[float, float]:
        """The point of S(t) (approximated by `region`) nearest to the robot at (rx, ry)."""
        p0, _ = nearest_points(region, shapely.Point(rx, ry))
        a, b = self.radii(t)
        dx, dy = rx - self.cuts.ox, ry - self.cuts.oy
        norm = math.hypot(dx, dy) or 1.0
        candidates = [(rx, ry)] + [(self.cuts.ox + r * dx / norm, self.cuts.oy + r * dy / norm) for r in (a, b)]
        candidates += self.cuts.obstacles.escape_points(self.cuts.idx, t, rx, ry)
        exact = [q for q in candidates if self.contains(q[0], q[1], t)]
        return min(exact + [(p0.x, p0.y)], key=lambda q: math.hypot(q[0] - rx, q[1] - ry))


def optimal_pose(cuts: CutSets, profile: RobotProfile, robot_xy: tuple[float, float]) -> OptimalPose:
    """p* for the object of `cuts`, the robot standing at robot_xy."""
    sets = DepthSets(cuts)
    t_star, t_tie, region = sets.ties()
    x, y = sets.nearest(t_tie, region, *robot_xy)
    c = cuts.obstacles.constraint(x, y, cuts.d_max)
    yaw = working_heading(x, y, cuts.ox, cuts.oy, profile)
    c_star = max(min(1.0, t_star / cuts.d_max), c)  # p* lies on P_R, so the maximum is at least C~(p*)
    return OptimalPose(float(x), float(y), yaw, c_star, c)
