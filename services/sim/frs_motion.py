"""Each grasp type's own ring read off the grasp motion (beyond the thesis; docs/clutter.md, "Per-type reach").

The thesis's Ch. 3 procedure (frs.py) checks the final configuration only, and the HDZ-g stays so. A grasp in the
simulator is a motion (grasp_motion.py): a pre-grasp 8-12 cm back, the approach, the lift and the retreat, with
the object itself in the way of everything but the fingers. So here, at each build altitude, the milk box is put
square to the approach on the build's table every STEP along the working direction, each type's whole motion is
planned, and the type's ring is the longest run of distances where it plans: r_c its middle, the support half its
length (to halfway to the first distance that fails) and the plateau half the support (the COB3's trapezoid,
0.03535 of 0.0707, has the same shape). A layer keeps the intersection over its altitudes.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import msgspec
import numpy as np

from services.sim.frs import TABLE_FAR, TABLE_HALF_WIDTH, TABLE_NEAR, frs_world
from services.sim.grasp_motion import Failed, GraspMotion
from services.sim.grasping import GRASP_TYPES
from shared.environment import GraspableObject
from shared.geometry import Box
from shared.profile import RobotProfile, TypeRing, intersect_rings

STEP = 0.025
R_MIN = 0.45
R_MAX = 1.25
"""The distances tried: the build grid's span along the working direction (frs.BuildGrid)."""
PROBE = GraspableObject("MilkBox0", "MilkBox", "table", 0.0, 0.0, 0.07, 0.07, 0.2)
"""The maps' milk box (docs/design.md §4)."""


def distances() -> np.ndarray:
    """The base-to-object distances tried."""
    return np.arange(R_MIN, R_MAX + 1e-9, STEP)


def motion_runs(z: float, working_deg: float, tick: Callable[[], None] = lambda: None) -> dict[str, np.ndarray]:
    """Per grasp type, at which distances() its whole motion plans for the milk box centred at altitude z, the box
    on a table as in the Ch. 3 build, square to the approach, along the working direction from the base."""
    world = frs_world()
    try:
        a = math.radians(working_deg)
        mid = (TABLE_NEAR + TABLE_FAR) / 2
        world.add_box(Box("table", mid * math.cos(a), mid * math.sin(a), working_deg, TABLE_FAR - TABLE_NEAR, 2 * TABLE_HALF_WIDTH, z - PROBE.h / 2))
        rs = distances()
        out: dict[str, np.ndarray] = {t: np.zeros(rs.size, dtype=bool) for t in GRASP_TYPES}
        for k, r in enumerate(rs):
            obj = msgspec.structs.replace(PROBE, x=float(r * math.cos(a)), y=float(r * math.sin(a)), yaw=working_deg)
            body = world.add_object(obj, z)
            motion = GraspMotion(world.robot, world.names, body, PROBE.h)
            for t in GRASP_TYPES:
                try:
                    motion.plan(t)
                    out[t][k] = True
                except Failed:
                    pass
            world.remove_object(PROBE.name)
            tick()
        return out
    finally:
        world.close()


def run_ring(works: np.ndarray) -> tuple[float, float, float] | None:
    """(r_c, plateau, support) of the longest run of distances where a type works, None if it never does."""
    best: tuple[int, int] | None = None
    k = 0
    while k < works.size:
        if works[k]:
            j = k
            while j + 1 < works.size and works[j + 1]:
                j += 1
            if best is None or j - k > best[1] - best[0]:
                best = (k, j)
            k = j + 1
        else:
            k += 1
    if best is None:
        return None
    rs = distances()
    r_c = (rs[best[0]] + rs[best[1]]) / 2
    support = (rs[best[1]] - rs[best[0]]) / 2 + STEP / 2
    return round(float(r_c), 4), round(float(support / 2), 4), round(float(support), 4)


def with_motion_rings(profile: RobotProfile, altitudes: list[float], tick: Callable[[], None] = lambda: None) -> RobotProfile:
    """The profile with each reachable layer's per-type rings read off the grasp motion at the altitudes in it (a
    type that does not plan at one of them is left out of the layer); the HDZ-g rings are kept."""
    runs = {z: motion_runs(z, profile.working_direction_deg, tick) for z in altitudes}
    layers = []
    for layer in profile.layers:
        inside = [z for z in altitudes if layer.contains(z)]
        if not layer.reachable or not inside:
            layers.append(layer)
            continue
        types = []
        for t in GRASP_TYPES:
            rings = [run_ring(runs[z][t]) for z in inside]
            band = intersect_rings([r for r in rings if r is not None]) if all(r is not None for r in rings) else None
            if band is not None:
                types.append(TypeRing(t, *band))
        layers.append(msgspec.structs.replace(layer, grasp_types=types))
    return msgspec.structs.replace(profile, layers=layers)
