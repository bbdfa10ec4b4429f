"""Each grasp type's ring read off the grasp motion (frs_motion.py), against the simulator's own grasp motion."""

from __future__ import annotations

import numpy as np
import pytest

from services.sim.frs import load_sim_profile
from services.sim.frs_motion import PROBE, STEP, distances, motion_runs, run_ring
from services.sim.grasp_motion import Failed, GraspMotion
from services.sim.world import World
from shared.environment import Environment
from shared.geometry import Box, Pose2D

Z = 0.84
"""The milk box on a 0.74 m table (the maps' Table0)."""


@pytest.fixture(scope="module")
def runs() -> dict[str, np.ndarray]:
    return motion_runs(Z, 180.0)


def test_a_run_gives_its_middle_and_half_its_length() -> None:
    works = np.zeros(distances().size, dtype=bool)
    works[4:9] = True
    works[20:22] = True  # a shorter run further out does not count
    r_c, plateau, support = run_ring(works)
    assert r_c == pytest.approx(distances()[6]) and support == pytest.approx(2 * STEP + STEP / 2) and plateau == pytest.approx(support / 2, abs=1e-4)
    assert run_ring(np.zeros(distances().size, dtype=bool)) is None


def test_the_shipped_rings_are_where_each_whole_motion_plans(runs: dict[str, np.ndarray]) -> None:
    layer = load_sim_profile().layer_at(Z)
    rs = distances()
    for ring in layer.grasp_types:
        inside = (rs > ring.r_c - ring.support + STEP / 2 - 1e-9) & (rs < ring.r_c + ring.support - STEP / 2 + 1e-9)
        assert inside.any() and runs[ring.grasp_type][inside].all(), ring
    top, front = layer.for_types(["top"]), layer.for_types(["front"])
    assert top.r_c + top.support < layer.r_c + layer.support, "the top grasp's approach from above runs out before the HDZ-g's outer edge"
    assert front.r_c - front.support > layer.r_c - layer.support, "the front grasp's pre-grasp needs the object further than the HDZ-g's inner edge"


def _side_grasp_plans(yaw_off: float) -> bool:
    """Whether a left grasp of the milk box 0.78 m behind the base plans with the box turned yaw_off off square."""
    world = World(Environment("square", "", []))
    try:
        world.robot.set_base(Pose2D(0.0, 0.0, 0.0))
        world.add_box(Box("table", -0.78, 0.0, 0.0, 0.3, 0.3, Z - PROBE.h / 2))
        obj = PROBE.__class__(PROBE.name, PROBE.cls, "table", -0.78, 0.0, PROBE.l, PROBE.w, PROBE.h, yaw_off)
        body = world.add_object(obj, Z)
        try:
            GraspMotion(world.robot, world.names, body, PROBE.h).plan("left")
        except Failed:
            return False
        return True
    finally:
        world.close()


def test_a_side_grasp_comes_in_square_to_the_box() -> None:
    """Up to 9 deg off square, not at 12 deg (what the grounding's SQUARE_TOL_DEG of 6 deg keeps inside)."""
    assert all(_side_grasp_plans(a) for a in (0.0, 6.0, 9.0))
    assert not _side_grasp_plans(12.0), "the palm meets the box's corner"
