"""Base navigation: A* on an occupancy grid of the furniture, walls and round obstacles inflated by the
base radius, then line-of-sight smoothing. Pure geometry (numpy, shapely), no PyBullet.

Cells are free (clearance >= radius), soft (a little less: only to leave it when the start is there)
or hard. A region goal ends on the first path point inside the region ("done on entry").
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from services.sim.errors import SimFailure
from shared.environment import Environment

RESOLUTION = 0.05
SOFT_BAND = 0.1
ENTRY_STEP = 0.01
MAP_MARGIN = 1.0
FREE, SOFT, HARD = 0, 1, 2
NEIGHBOURS = [(dx, dy, math.hypot(dx, dy)) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]


@dataclass(frozen=True)
class Path:
    """A planned collision-free polyline from the start to the goal (or to the region entry)."""

    points: list[tuple[float, float]]

    @property
    def length(self) -> float:
        """Total length in metres."""
        return sum(math.dist(a, b) for a, b in zip(self.points, self.points[1:]))


def obstacle_shapes(env: Environment) -> list[tuple[str, BaseGeometry]]:
    """Every obstacle of a map as a named floor geometry: furniture footprints, cylinders, wall segments."""
    shapes: list[tuple[str, BaseGeometry]] = [(f.name, Polygon(f.box().corners())) for f in env.furniture]
    shapes += [(f"cylinder{i}", Point(c.x, c.y).buffer(c.r)) for i, c in enumerate(env.cylinders)]
    shapes += [(f"wall{i}", LineString([w.a, w.b])) for i, w in enumerate(env.walls)]
    return shapes


class NavMap:
    """Occupancy grid of one map for a round base of `radius`."""

    def __init__(self, env: Environment, radius: float, resolution: float = RESOLUTION) -> None:
        self.radius = radius
        self.res = resolution
        self.shapes = obstacle_shapes(env)
        self.union = shapely.union_all([g for _, g in self.shapes])
        shapely.prepare(self.union)
        lo_x, lo_y, hi_x, hi_y = self.union.bounds
        if not env.walls:
            lo_x, lo_y, hi_x, hi_y = lo_x - MAP_MARGIN, lo_y - MAP_MARGIN, hi_x + MAP_MARGIN, hi_y + MAP_MARGIN
        self.bounds = shapely.box(lo_x, lo_y, hi_x, hi_y)
        self.x0, self.y0 = lo_x, lo_y
        self.nx = int(math.ceil((hi_x - lo_x) / resolution))
        self.ny = int(math.ceil((hi_y - lo_y) / resolution))
        xs, ys = np.meshgrid(lo_x + (np.arange(self.nx) + 0.5) * resolution, lo_y + (np.arange(self.ny) + 0.5) * resolution, indexing="ij")
        self.cx, self.cy = xs, ys
        clearance = shapely.distance(self.union, shapely.points(xs.ravel(), ys.ravel())).reshape(xs.shape)
        self.state = np.full(xs.shape, HARD, dtype=np.int8)
        self.state[clearance >= radius - SOFT_BAND] = SOFT
        self.state[clearance >= radius] = FREE

    def clearance(self, x: float, y: float) -> float:
        """Distance from a floor point to the nearest obstacle."""
        return float(self.union.distance(Point(x, y)))

    def blocker(self, x: float, y: float) -> str | None:
        """Name of the obstacle a base centred at (x, y) would touch, or 'the map edge', else None."""
        if not self.bounds.contains(Point(x, y)):
            return "the map edge"
        pt = Point(x, y)
        hits = [(g.distance(pt), name) for name, g in self.shapes if g.distance(pt) < self.radius]
        return min(hits)[1] if hits else None

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """Grid indices of the cell holding a floor point (clamped to the grid)."""
        i = min(self.nx - 1, max(0, int((x - self.x0) / self.res)))
        j = min(self.ny - 1, max(0, int((y - self.y0) / self.res)))
        return i, j

    def _astar(self, start: tuple[int, int], goal: tuple[int, int], done: np.ndarray) -> list[tuple[int, int]] | None:
        """Cells from start to the first cell with done[cell] (heuristic towards goal); None if cut off."""
        gx, gy = goal
        state = self.state
        best = {start: 0.0}
        parent: dict[tuple[int, int], tuple[int, int]] = {}
        heap = [(math.hypot(start[0] - gx, start[1] - gy), 0.0, start)]
        while heap:
            _, g, cur = heapq.heappop(heap)
            if g > best[cur]:
                continue
            if done[cur]:
                cells = [cur]
                while cells[-1] in parent:
                    cells.append(parent[cells[-1]])
                return cells[::-1]
            cur_soft = state[cur] != FREE
            for dx, dy, step in NEIGHBOURS:
                nxt = (cur[0] + dx, cur[1] + dy)
                if not (0 <= nxt[0] < self.nx and 0 <= nxt[1] < self.ny):
                    continue
                s = state[nxt]
                if s == HARD or (s == SOFT and not cur_soft and not done[nxt]):
                    continue
                ng = g + step
                if ng < best.get(nxt, math.inf):
                    best[nxt] = ng
                    parent[nxt] = cur
                    heapq.heappush(heap, (ng + math.hypot(nxt[0] - gx, nxt[1] - gy), ng, nxt))
        return None

    def _visible(self, a: tuple[float, float], b: tuple[float, float], need: float) -> bool:
        """Whether the straight segment a-b keeps at least `need` clearance."""
        return bool(self.union.distance(LineString([a, b])) >= need - 1e-9)

    def _smooth(self, pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
        """Greedy line-of-sight shortcutting; segments keep min(radius, clearance of their ends)."""
        clr = [min(self.radius, self.clearance(*q)) for q in pts]
        out, i = [pts[0]], 0
        while i < len(pts) - 1:
            j = len(pts) - 1
            while j > i + 1 and not self._visible(pts[i], pts[j], min(clr[i], clr[j])):
                j -= 1
            out.append(pts[j])
            i = j
        return out

    def _plan(self, start: tuple[float, float], toward: tuple[float, float], done: np.ndarray, end: tuple[float, float] | None = None) -> list[tuple[float, float]]:
        """A* from the exact start to the first done cell (heading toward `toward`), ending at `end` if
        given (else at that cell's centre), then smoothing."""
        cells = self._astar(self.cell(*start), self.cell(*toward), done)
        if cells is None:
            raise SimFailure("unreachable", f"no collision-free path from ({start[0]:.2f}, {start[1]:.2f}) to ({toward[0]:.2f}, {toward[1]:.2f})")
        pts = [start] + [(float(self.cx[c]), float(self.cy[c])) for c in cells[1:]]
        if end is not None:
            pts = pts[:-1] + [end] if len(pts) > 1 else [start, end]
        return self._smooth(pts)

    def to_pose(self, start: tuple[float, float], goal: tuple[float, float]) -> Path:
        """Path to an exact location; SimFailure if the goal is off the map or too close to an obstacle."""
        hit = self.blocker(*goal)
        if hit is not None:
            raise SimFailure("unreachable", f"target ({goal[0]:.2f}, {goal[1]:.2f}) collides with {hit} (base radius {self.radius:.2f} m, clearance {self.clearance(*goal):.2f} m)")
        done = np.zeros(self.state.shape, dtype=bool)
        done[self.cell(*goal)] = True
        return Path(self._plan(start, goal, done, goal))

    def into_region(self, start: tuple[float, float], region: Polygon) -> Path:
        """Path that ends where it first enters the free part of `region`; SimFailure if that part is empty."""
        if region.is_empty or not region.is_valid or region.area <= 0:
            raise SimFailure("bad_request", "the target region is empty or not a valid polygon")
        inside = shapely.contains_xy(region, self.cx, self.cy) & (self.state == FREE)
        if not inside.any():
            raise SimFailure("bad_request", f"the target region (area {region.area:.3f} m2) has no collision-free location for the base")
        if region.contains(Point(start)) and self.blocker(*start) is None:
            return Path([start])
        goal_idx = np.argwhere(inside)
        d = np.hypot(self.cx[inside] - start[0], self.cy[inside] - start[1])
        gi, gj = goal_idx[int(np.argmin(d))]
        pts = self._plan(start, (float(self.cx[gi, gj]), float(self.cy[gi, gj])), inside)
        return Path(_until_inside(pts, region))


def _until_inside(pts: list[tuple[float, float]], region: Polygon) -> list[tuple[float, float]]:
    """The polyline cut at its first point inside the region (sampled every ENTRY_STEP)."""
    out = [pts[0]]
    for a, b in zip(pts, pts[1:]):
        n = max(1, int(math.ceil(math.dist(a, b) / ENTRY_STEP)))
        ts = np.arange(1, n + 1) / n
        xs, ys = a[0] + (b[0] - a[0]) * ts, a[1] + (b[1] - a[1]) * ts
        hit = np.flatnonzero(shapely.contains_xy(region, xs, ys))
        if hit.size:
            out.append((float(xs[hit[0]]), float(ys[hit[0]])))
            return out
        out.append(b)
    return out
