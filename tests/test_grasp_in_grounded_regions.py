"""Validation of the built sim profile as the grounding loads it (issue 6): base poses sampled in grounded
regions, with navigation and detection errors, grasp in the simulator at least 99% of the time on every
furniture surface of the shipped maps; poses beyond the support ring lose the HDZ-g (some grasp type fails)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from services.grounding.errors import NoCollisionFreePose
from services.grounding.frs import working_heading
from services.grounding.grasp import ground_grasp
from services.grounding.obstacles import Obstacles
from services.sim.grasping import GRASP_TYPES, GraspSolver
from services.sim.navigation import NavMap
from services.sim.robot import BASE_RADIUS
from services.sim.simulation import disc
from services.sim.world import World
from shared.environment import Environment, Furniture, GraspableObject, environment_names, load_environment
from shared.geometry import Point3D, Pose2D
from shared.profile import UnreachableAltitude, load_profile

E_NAV, E_OBJ = 0.02, 0.005
SAMPLES = 20
INSET = 0.1
MILK = (0.07, 0.07, 0.2)
GRIP_ROOM = 0.12
BEYOND = 0.075  # a layer's band is the intersection of its altitudes' bands (frs.MERGE_SHIFT) plus one grid cell


def surface_spots(f: Furniture) -> list[tuple[float, float]]:
    """Object spots at the middle of each side of a surface, INSET inside the edge."""
    c, s = math.cos(math.radians(f.yaw)), math.sin(math.radians(f.yaw))
    local = [(f.l / 2 - INSET, 0.0), (-f.l / 2 + INSET, 0.0), (0.0, f.w / 2 - INSET), (0.0, -f.w / 2 + INSET)]
    return [(f.x + c * u - s * v, f.y + s * u + c * v) for u, v in local]


def _pool(rng: np.random.Generator, region: shapely.Geometry, nav: NavMap, n: int = 4000) -> list[tuple[float, float]]:
    """Uniform points of the region where the base fits inside the map (what navigate can enter)."""
    lo_x, lo_y, hi_x, hi_y = region.bounds
    xs, ys = rng.uniform(lo_x, hi_x, n), rng.uniform(lo_y, hi_y, n)
    keep = shapely.contains_xy(region, xs, ys)
    return [(float(x), float(y)) for x, y in zip(xs[keep], ys[keep], strict=True) if nav.blocker(x, y) is None]


def _same_side(pool: list[tuple[float, float]], obj: tuple[float, float], walls: shapely.Geometry) -> list[tuple[float, float]]:
    """The points from which the object is not behind a wall (the 2-D grounding lets a ring cross a wall)."""
    return [pt for pt in pool if not shapely.LineString([pt, obj]).intersects(walls)]


def _stands_free(env: Environment, f: Furniture, x: float, y: float) -> bool:
    """Whether the gripper has room around an object at (x, y): no other piece nor a wall within GRIP_ROOM
    (the 2-D grounding cannot see an arm hitting a wall or a tall neighbour right beside the object)."""
    foot = shapely.Point(x, y).buffer(GRIP_ROOM)
    others = [shapely.Polygon(g.box().corners()) for g in env.furniture if g.name != f.name]
    walls = [shapely.LineString([w.a, w.b]) for w in env.walls]
    return not any(foot.intersects(o) for o in others + walls)


def validate(env: Environment, rng: np.random.Generator) -> dict[str, int]:
    """Counts over every surface spot of a map: in-region grasps tried and succeeded, beyond-ring poses
    tried and how many still had the full HDZ-g, spots skipped (no gripper room beside another piece
    or a wall, its altitude is unreachable, or no part of the region lies inside the map), and spots
    whose region also reached behind a wall (those samples are left out)."""
    profile = load_profile("sim")
    obstacles = Obstacles([f.box() for f in env.furniture], env.cylinders, env.walls)
    counts = {"inside": 0, "inside_ok": 0, "outside": 0, "outside_hdz": 0, "outside_any": 0, "skipped": 0, "behind_wall": 0}
    walls = shapely.union_all([shapely.LineString([w.a, w.b]) for w in env.walls])
    nav = NavMap(env, BASE_RADIUS)
    world = World(env)
    solver = GraspSolver(world.robot, world.names)
    try:
        for f in env.furniture:
            for k, (ox, oy) in enumerate(surface_spots(f)):
                z = f.h + MILK[2] / 2
                if not _stands_free(env, f, ox, oy):
                    counts["skipped"] += 1
                    continue
                try:
                    g = ground_grasp(Point3D(ox, oy, z), Pose2D(0, 0, 0), obstacles, profile, E_NAV + E_OBJ)
                except (UnreachableAltitude, NoCollisionFreePose):
                    counts["skipped"] += 1
                    continue
                everywhere = _pool(rng, g.region.polygon, nav)
                pool = _same_side(everywhere, (ox, oy), walls)
                counts["behind_wall"] += len(pool) < len(everywhere)
                if not pool:
                    counts["skipped"] += 1
                    continue
                dx, dy = disc(rng, E_OBJ)
                body = world.add_object(GraspableObject(f"{f.name}-{k}", "MilkBox", f.name, ox + dx, oy + dy, *MILK), z)
                true = (ox + dx, oy + dy, z)
                for _ in range(SAMPLES):
                    x, y = pool[int(rng.integers(len(pool)))]
                    yaw = working_heading(x, y, ox, oy, profile) + rng.uniform(-1, 1)
                    nx, ny = disc(rng, E_NAV)
                    world.robot.set_base(Pose2D(x + nx, y + ny, yaw))
                    counts["inside"] += 1
                    counts["inside_ok"] += any(solver.check(t, true, body).ok for t in GRASP_TYPES)
                layer = profile.layer_at(z)
                bearing = math.atan2(g.pose.y - oy, g.pose.x - ox)
                for d in (layer.r_c - layer.support - BEYOND, layer.r_c + layer.support + BEYOND):
                    x, y = ox + d * math.cos(bearing), oy + d * math.sin(bearing)
                    world.robot.set_base(Pose2D(x, y, working_heading(x, y, ox, oy, profile)))
                    ok = [solver.check(t, true, body).ok for t in GRASP_TYPES]
                    counts["outside"] += 1
                    counts["outside_hdz"] += all(ok)
                    counts["outside_any"] += any(ok)
                world.remove_body(body)
    finally:
        world.close()
    return counts


@pytest.mark.parametrize("name", environment_names())
def test_grounded_regions_grasp_and_beyond_the_ring_does_not(name: str) -> None:
    c = validate(load_environment(name), np.random.default_rng(11))
    rate = c["inside_ok"] / c["inside"]
    report = f"{name}: {c}, in-region success {rate:.3f}"
    print(report)
    assert c["inside"] >= 10 * SAMPLES, report
    assert rate >= 0.99, report
    assert c["outside_hdz"] == 0, report
