"""Base navigation: A* on an occupancy grid of the furniture, walls and round obstacles inflated by the
base radius, then line-of-sight smoothing. Pure geometry (numpy, shapely), no PyBullet.

Cells are free (clearance >= radius), soft (a little less: only to leave it when the start is there)
or hard. A region goal ends on the first path point inside the region's collision-free part ("done on
entry"); a region too thin to hold a cell centre is entered by a short straight segment from a free cell
next to it, to its nearest point.
"""

from __future__ import annotations

import copy
import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from services.sim.errors import SimFailure
from shared.environment import Environment

RESOLUTION = 0.05
SOFT_BAND = 0.1
SOFT_COST = 5.0
"""How much more a step on a soft cell costs on a map with discs (leave a person's clearance the short way)."""
ENTRY_STEP = 0.01
ENTRY_REACH = 2 * RESOLUTION
CLEARANCE_TOL = 1e-3
MAP_MARGIN = 1.0
AWAY_WITHIN = 3.0
"""How far the base looks for a spot to give way from."""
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

    def samples(self, step: float) -> list[tuple[float, float]]:
        """Points along the path every `step` metres from its start, and its end."""
        if len(self.points) < 2:
            return list(self.points)
        line = shapely.LineString(self.points)
        at = shapely.line_interpolate_point(line, np.append(np.arange(0.0, line.length, step), line.length))
        return [(float(x), float(y)) for x, y in shapely.get_coordinates(at)]

    def prefix(self, fraction: float) -> Path:
        """The first `fraction` of the path by length: what has been driven that far into it."""
        left = min(1.0, max(0.0, fraction)) * self.length
        out = [self.points[0]]
        for a, b in zip(self.points, self.points[1:]):
            d = math.dist(a, b)
            if d >= left:
                t = left / d if d > 0 else 0.0
                out.append((a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t))
                return Path(out)
            out.append(b)
            left -= d
        return Path(out)


@dataclass(frozen=True)
class Disc:
    """Something round on the floor that moves (a person, another robot) where it stands now: its body radius r
    and the clearance `keep` the base keeps from it, edge to edge."""

    name: str
    x: float
    y: float
    r: float
    keep: float = 0.0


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
        self.discs: tuple[Disc, ...] = ()
        self.shapes = obstacle_shapes(env)
        self.union = shapely.union_all([g for _, g in self.shapes])
        shapely.prepare(self.union)
        lo_x, lo_y, hi_x, hi_y = self.union.bounds
        if not env.walls:
            lo_x, lo_y, hi_x, hi_y = lo_x - MAP_MARGIN, lo_y - MAP_MARGIN, hi_x + MAP_MARGIN, hi_y + MAP_MARGIN
        self.bounds = shapely.box(lo_x, lo_y, hi_x, hi_y)
        self.keepout = self.union.buffer(radius + CLEARANCE_TOL)
        self.interior = self.bounds.buffer(-CLEARANCE_TOL)
        self.x0, self.y0 = lo_x, lo_y
        self.nx = int(math.ceil((hi_x - lo_x) / resolution))
        self.ny = int(math.ceil((hi_y - lo_y) / resolution))
        xs, ys = np.meshgrid(lo_x + (np.arange(self.nx) + 0.5) * resolution, lo_y + (np.arange(self.ny) + 0.5) * resolution, indexing="ij")
        self.cx, self.cy = xs, ys
        clearance = shapely.distance(self.union, shapely.points(xs.ravel(), ys.ravel())).reshape(xs.shape)
        self.state = np.full(xs.shape, HARD, dtype=np.int8)
        self.state[clearance >= radius - SOFT_BAND] = SOFT
        self.state[clearance >= radius] = FREE

    def avoiding(self, discs: Sequence[Disc]) -> NavMap:
        """This map with discs standing on it: cells within a disc's body plus the base radius are hard, those
        within its clearance on top soft (a base already there may leave, none may enter), so a path goes around
        them and a region's part they cover is no goal. A path from within a clearance leaves it cell by cell, the
        soft cells costing SOFT_COST times more, so it backs away rather than skirting the person."""
        if not discs:
            return self
        out = copy.copy(self)
        out.discs = tuple(discs)
        out.shapes = self.shapes + [(d.name, Point(d.x, d.y).buffer(d.r + d.keep)) for d in discs]
        out.union = shapely.union_all([self.union] + [g for _, g in out.shapes[len(self.shapes):]])
        shapely.prepare(out.union)
        out.keepout = out.union.buffer(self.radius + CLEARANCE_TOL)
        out.state = self.state.copy()
        for d in discs:
            centre = np.hypot(self.cx - d.x, self.cy - d.y)
            out.state[(centre < d.r + d.keep + self.radius) & (out.state == FREE)] = SOFT
            out.state[centre < d.r + self.radius] = HARD
        return out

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

    def free(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """For many base centres at once, whether blocker() finds nothing there: the same tests, vectorised."""
        pts = shapely.points(xs, ys)
        out = shapely.contains(self.bounds, pts)
        for _, g in self.shapes:
            out &= shapely.distance(g, pts) >= self.radius
        return np.asarray(out, dtype=bool)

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
                ng = g + (step * SOFT_COST if self.discs and s == SOFT else step)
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
            while j > i + 1 and ((self.discs and min(clr[i], clr[j]) < self.radius) or not self._visible(pts[i], pts[j], min(clr[i], clr[j]))):
                j -= 1
            out.append(pts[j])
            i = j
        return out

    def _route(self, start: tuple[float, float], toward: tuple[float, float], done: np.ndarray) -> list[tuple[int, int]]:
        """A* cells from the exact start to the first done cell (heading toward `toward`); SimFailure if cut off."""
        cells = self._astar(self.cell(*start), self.cell(*toward), done)
        if cells is None:
            raise SimFailure("unreachable", f"no collision-free path from ({start[0]:.2f}, {start[1]:.2f}) to ({toward[0]:.2f}, {toward[1]:.2f})")
        return cells

    def _centre(self, cell: tuple[int, int]) -> tuple[float, float]:
        """The floor point at the centre of a cell."""
        return float(self.cx[cell]), float(self.cy[cell])

    def to_pose(self, start: tuple[float, float], goal: tuple[float, float]) -> Path:
        """Path to an exact location; SimFailure if the goal is off the map or too close to an obstacle."""
        hit = self.blocker(*goal)
        if hit is not None:
            raise SimFailure("unreachable", f"target ({goal[0]:.2f}, {goal[1]:.2f}) collides with {hit} (base radius {self.radius:.2f} m, clearance {self.clearance(*goal):.2f} m)")
        done = np.zeros(self.state.shape, dtype=bool)
        done[self.cell(*goal)] = True
        cells = self._route(start, goal, done)
        return Path(self._smooth([start] + [self._centre(c) for c in cells[1:-1]] + [goal]))

    def away_from(self, start: tuple[float, float], keep: Sequence[tuple[float, float, float]], within: float = AWAY_WITHIN) -> Path | None:
        """A path to the nearest free spot within `within` of the start whose centre is at least r from every point
        (x, y, r) of `keep` (where people are about to walk), to give way; None if there is none."""
        x0, y0 = start
        done = (self.state == FREE) & (np.hypot(self.cx - x0, self.cy - y0) <= within)
        for x, y, r in keep:
            done &= np.hypot(self.cx - x, self.cy - y) >= r
        if not done.any():
            return None
        cells = self._astar(self.cell(*start), self.cell(*start), done)
        if cells is None:
            return None
        return Path(self._smooth([start] + [self._centre(c) for c in cells[1:]]))

    def into_region(self, start: tuple[float, float], region: Polygon) -> Path:
        """Path that ends where it first enters the collision-free part of `region` (on the grid to a free cell in
        or next to that part, then straight to its nearest point); SimFailure if that part is empty or cut off."""
        if region.is_empty or not region.is_valid or region.area <= 0:
            raise SimFailure("bad_request", "the target region is empty or not a valid polygon")
        free = region.intersection(self.interior).difference(self.keepout)
        if free.area <= 0:
            raise SimFailure("bad_request", f"the target region (area {region.area:.3f} m2) has no collision-free location for the base")
        if region.contains(Point(start)) and self.blocker(*start) is None:
            return Path([start])
        done, entries = self._entry_cells(free)
        if not done.any():
            raise SimFailure("unreachable", f"no free grid cell reaches the collision-free part of the target region (area {free.area:.4f} m2)")
        goal_idx = np.argwhere(done)
        d = np.hypot(self.cx[done] - start[0], self.cy[done] - start[1])
        cells = self._route(start, self._centre(tuple(goal_idx[int(np.argmin(d))])), done)
        pts = [start] + [self._centre(c) for c in (cells[1:] if len(cells) > 1 else cells)]
        if cells[-1] in entries:
            pts.append(entries[cells[-1]])
        return Path(_until_inside(self._smooth(pts), free))

    def _entry_cells(self, free: BaseGeometry) -> tuple[np.ndarray, dict[tuple[int, int], tuple[float, float]]]:
        """Where a region goal may end: free cells in `free`, and free cells within ENTRY_REACH of it with a clear
        straight segment to its nearest point, just inside (returned with that point, the path's last one)."""
        core = free.buffer(-CLEARANCE_TOL)
        target = free if core.is_empty else core
        lo_x, lo_y, hi_x, hi_y = free.bounds
        i0, j0 = self.cell(lo_x - ENTRY_REACH, lo_y - ENTRY_REACH)
        i1, j1 = self.cell(hi_x + ENTRY_REACH, hi_y + ENTRY_REACH)
        window = (slice(i0, i1 + 1), slice(j0, j1 + 1))
        centres = shapely.points(self.cx[window], self.cy[window])
        dist = shapely.distance(free, centres)
        near = (self.state[window] == FREE) & (dist <= ENTRY_REACH)
        outside = np.argwhere(near & (dist > 0))
        segments = shapely.shortest_line(target, centres[tuple(outside.T)])
        clear = shapely.distance(self.union, segments) >= self.radius - 1e-9
        done = np.zeros(self.state.shape, dtype=bool)
        done[window] = near & (dist == 0)
        entries = {}
        for (i, j), segment in zip(outside[clear], segments[clear]):
            cell = (int(i) + i0, int(j) + j0)
            done[cell] = True
            x, y = segment.coords[0]
            entries[cell] = (float(x), float(y))
        return done, entries


def _until_inside(pts: list[tuple[float, float]], region: BaseGeometry) -> list[tuple[float, float]]:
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
