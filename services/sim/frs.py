"""The thesis Ch. 3 procedure run on the simulated robot: build its multi-layer FRS profile.

At each altitude an object is placed at every cell of a grid behind the base (on a table there), the
four grasp types are tried with IK and a collision check, and the HDZ-g is their intersection. The ring
is read along the working direction (the bearing of the HDZ-g's centroid): the optimal grasping
location is the middle of the HDZ-g run through the point deepest inside the HDZ-g, the support is that
run's half-length, the plateau that of the HDZ-g's interior, and the orientation tolerance the HDZ-g's
angular extent at r_c (the median over the altitudes). A ring thinner than one cell each side counts as
no usable HDZ-g. Consecutive altitudes with compatible rings merge into one layer (the intersection of
their bands); altitudes without a usable HDZ-g make unreachable layers.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from services.sim.grasping import GRASP_TYPES, GraspSolver
from services.sim.robot import BASE_RADIUS
from services.sim.world import World
from shared.environment import Environment
from shared.geometry import Box, Pose2D
from shared.profile import PROFILES_DIR, Layer, RobotProfile, TypeRing, decode_profile, intersect_rings

SIM_PROFILE = PROFILES_DIR / "sim.json"
PROBE_HEIGHT = 0.1
TABLE_NEAR = 0.40
TABLE_FAR = 1.6
TABLE_HALF_WIDTH = 0.8
RAY_STEP = 0.005
MERGE_SHIFT = 0.05


@dataclass(frozen=True)
class BuildGrid:
    """Where objects are placed, relative to the base at the origin heading +x: x and y cell centres."""

    resolution: float = 0.025
    x_min: float = -1.25
    x_max: float = -0.45
    y_half: float = 0.45

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The cell-centre coordinates along x and along y."""
        xs = np.arange(self.x_min, self.x_max + 1e-9, self.resolution)
        ys = np.arange(-self.y_half, self.y_half + 1e-9, self.resolution)
        return xs, ys


@dataclass(frozen=True)
class Ring:
    """The ring read off one altitude's HDZ-g (None fields mean no usable HDZ-g)."""

    optimal: tuple[float, float] | None
    r_c: float = 0.0
    plateau: float = 0.0
    support: float = 0.0
    tolerance_deg: float = 0.0
    working_deg: float = 180.0


@dataclass(frozen=True)
class AltitudeResult:
    """One altitude: the four workspaces (bool grids, x by y), the HDZ-g and its ring, and each workspace's ring."""

    z: float
    workspaces: dict[str, np.ndarray]
    hdz: np.ndarray
    ring: Ring
    type_rings: dict[str, Ring]


def workspaces_at(world: World, z: float, grid: BuildGrid, tick: Callable[[], None]) -> dict[str, np.ndarray]:
    """Try the four grasp types at every cell at altitude z (a table under the objects)."""
    table = world.add_box(Box("table", -(TABLE_NEAR + TABLE_FAR) / 2, 0.0, 0.0, TABLE_FAR - TABLE_NEAR, 2 * TABLE_HALF_WIDTH, z - PROBE_HEIGHT / 2))
    solver = GraspSolver(world.robot, world.names)
    xs, ys = grid.axes()
    out: dict[str, np.ndarray] = {t: np.zeros((xs.size, ys.size), dtype=bool) for t in GRASP_TYPES}
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            for t in GRASP_TYPES:
                out[t][i, j] = solver.check(t, (float(x), float(y), z)).ok
            tick()
    world.remove_body(table)
    return out


def _edge_distance(mask: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """For every cell, the distance to the nearest cell outside the mask (outside the grid counts too)."""
    res = xs[1] - xs[0]
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pad_x = np.concatenate([[xs[0] - res], xs, [xs[-1] + res]])
    pad_y = np.concatenate([[ys[0] - res], ys, [ys[-1] + res]])
    px, py = np.meshgrid(pad_x, pad_y, indexing="ij")
    outside = np.ones(px.shape, dtype=bool)
    outside[1:-1, 1:-1] = ~mask
    ox, oy = px[outside], py[outside]
    d = np.zeros(mask.shape)
    if mask.any():
        cx, cy = gx[mask], gy[mask]
        d[mask] = np.sqrt(((cx[:, None] - ox[None, :]) ** 2 + (cy[:, None] - oy[None, :]) ** 2).min(axis=1))
    return d


def _lookup(grid: np.ndarray, xs: np.ndarray, ys: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Values of the cells nearest to each point (False / 0 off the grid)."""
    res = xs[1] - xs[0]
    i = np.rint((points[:, 0] - xs[0]) / res).astype(int)
    j = np.rint((points[:, 1] - ys[0]) / res).astype(int)
    on = (i >= 0) & (i < xs.size) & (j >= 0) & (j < ys.size)
    out = np.zeros(len(points), dtype=grid.dtype)
    out[on] = grid[i[on], j[on]]
    return out


def _interval(mask: np.ndarray, xs: np.ndarray, ys: np.ndarray, points: np.ndarray, at: int) -> tuple[int, int]:
    """The run of sample points (indices into `points`) around index `at` whose nearest cell is in the mask."""
    inside = _lookup(mask, xs, ys, points)
    if not inside[at]:
        return at, at
    lo, hi = at, at
    while lo > 0 and inside[lo - 1]:
        lo -= 1
    while hi < len(inside) - 1 and inside[hi + 1]:
        hi += 1
    return lo, hi


def read_ring(hdz: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> Ring:
    """The optimal grasping location and the ring parameters read off an HDZ-g. The working direction is
    the bearing of the HDZ-g's centroid; on that ray, the HDZ-g run through the point deepest inside it
    gives the optimal location (its middle: away from both edges) and the support (half its length, to
    halfway between the last cell that grasps and the first that does not); the plateau reaches the
    centres of the extreme cells of the HDZ-g's interior (cells whose eight neighbours all grasp)."""
    if not hdz.any():
        return Ring(None)
    res = xs[1] - xs[0]
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    bearing = math.radians(round(math.degrees(math.atan2(gy[hdz].mean(), gx[hdz].mean()))))
    radii = np.arange(0.0, 2.0, RAY_STEP)
    ray = np.column_stack([radii * math.cos(bearing), radii * math.sin(bearing)])
    edge = _edge_distance(hdz, xs, ys)
    on_ray = _lookup(edge, xs, ys, ray)
    if on_ray.max() <= 0:
        return Ring(None)
    lo, hi = _interval(hdz, xs, ys, ray, int(np.argmax(on_ray)))
    at = (lo + hi) // 2
    r_c = float(radii[at])
    support = float(min(r_c - radii[lo], radii[hi] - r_c))
    interior = hdz & (edge > res * 1.5)
    plo, phi = _interval(interior, xs, ys, ray, at)
    plateau = float(min(r_c - radii[plo], radii[phi] - r_c)) - res / 2
    angles = bearing + np.radians(np.arange(-60.0, 60.0 + 1e-9, 0.5))
    arc = np.column_stack([r_c * np.cos(angles), r_c * np.sin(angles)])
    alo, ahi = _interval(hdz, xs, ys, arc, 120)
    tolerance = 0.5 * float(min(120 - alo, ahi - 120))
    if support < res or tolerance <= 0:
        return Ring(None)
    optimal = (float(ray[at, 0]), float(ray[at, 1]))
    return Ring(optimal, r_c, plateau if 0 < plateau < support else support / 2, support, tolerance, float(round(math.degrees(bearing) % 360.0)))


def load_sim_profile(path: Path = SIM_PROFILE) -> RobotProfile:
    """The simulated robot's built profile (the shipped file unless another path is given)."""
    return decode_profile(path.read_bytes())


def frs_world() -> World:
    """An empty world with the robot at the origin heading +x."""
    world = World(Environment("frs-build", "the thesis 3.1.2 grasping set-up", []))
    world.robot.set_base(Pose2D(0.0, 0.0, 0.0))
    return world


def build_altitudes(altitudes: list[float], grid: BuildGrid, tick: Callable[[], None] = lambda: None) -> list[AltitudeResult]:
    """Run the grasping simulation at every altitude; tick() once per grid cell done."""
    world = frs_world()
    try:
        xs, ys = grid.axes()
        out = []
        for z in altitudes:
            ws = workspaces_at(world, z, grid, tick)
            hdz = np.logical_and.reduce([ws[t] for t in GRASP_TYPES])
            out.append(AltitudeResult(z, ws, hdz, read_ring(hdz, xs, ys), {g: read_ring(ws[g], xs, ys) for g in GRASP_TYPES}))
        return out
    finally:
        world.close()


def _band(rings: list[Ring]) -> tuple[float, float, float] | None:
    """The intersection of the rings' support bands (shared.profile.intersect_rings)."""
    return intersect_rings([(r.r_c, r.plateau, r.support) for r in rings])


def _layer(name_z: tuple[float | None, float | None], group: list[AltitudeResult]) -> Layer:
    """One layer from its altitudes: the intersection of their HDZ-g support bands, and per grasp type that of
    the type's own workspace rings (a type none of whose altitudes has a usable ring is left out)."""
    lo, hi = name_z
    name = f"z{'-inf' if lo is None else f'{lo:.3f}'}..{'inf' if hi is None else f'{hi:.3f}'}"
    rings = [g.ring for g in group if g.ring.optimal is not None]
    band = _band(rings) if rings else None
    if band is None:
        return Layer(name, lo, hi, False)
    types = []
    for grasp_type in GRASP_TYPES:
        own = [g.type_rings[grasp_type] for g in group if g.type_rings[grasp_type].optimal is not None]
        ring = _band(own) if len(own) == len(group) else None
        if ring is not None:
            types.append(TypeRing(grasp_type, *ring))
    return Layer(name, lo, hi, True, *band, grasp_types=types)


def fit_profile(results: list[AltitudeResult], name: str = "sim", resolution: float = 0.025) -> RobotProfile:
    """Merge the altitudes into layers (bounds halfway between samples) and write the profile."""
    groups: list[list[AltitudeResult]] = []
    for res in results:
        prev = groups[-1] if groups else None
        if prev is not None and _compatible(prev, res, resolution):
            prev.append(res)
        else:
            groups.append([res])
    layers = []
    for k, group in enumerate(groups):
        lo = None if k == 0 else round((groups[k - 1][-1].z + group[0].z) / 2, 4)
        hi = None if k == len(groups) - 1 else round((group[-1].z + groups[k + 1][0].z) / 2, 4)
        layers.append(_layer((lo, hi), group))
    reach = [r.ring for r in results if r.ring.optimal is not None]
    tolerance = float(np.median([r.tolerance_deg for r in reach])) if reach else 10.0
    working = float(np.median([r.working_deg for r in reach])) if reach else 180.0
    return RobotProfile(name, working, tolerance, BASE_RADIUS, layers, description=f"simulated Care-O-bot-like robot, built by `srs frs build` (thesis Ch. 3, {resolution * 100:g} cm grid)")


def _compatible(group: list[AltitudeResult], res: AltitudeResult, resolution: float) -> bool:
    """Whether an altitude joins the current layer: both unreachable, or rings close enough that the
    intersection of the support bands keeps at least two cells."""
    a, b = group[0].ring, res.ring
    if a.optimal is None or b.optimal is None:
        return a.optimal is None and b.optimal is None
    rings = [g.ring for g in group] + [b]
    inner = max(r.r_c - r.support for r in rings)
    outer = min(r.r_c + r.support for r in rings)
    return abs(a.r_c - b.r_c) <= MERGE_SHIFT and outer - inner >= 2 * resolution
