"""The baselines of `srs bench fetch`: the original SRS code's circle search, the naive stand-off from the
nearest edge and the sampling placer's choice, on small explicit scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.grounding.baselines import (
    NAIVE_STANDOFF,
    SAMPLED_RADII,
    SRS_CLEARANCE,
    SRS_RADII,
    naive_pose,
    sampled_pose,
    srs_pose,
)
from services.grounding.errors import NoCollisionFreePose
from services.grounding.frs import working_heading
from services.grounding.obstacles import Obstacles
from shared.geometry import Box, Point3D, Pose2D
from shared.profile import load_profile

SIM = load_profile("sim")
TABLE = Box("Table", 0.0, 0.0, 0.0, 1.0, 1.0, 0.74)
EAST = Pose2D(3.0, 0.0, 0.0)


def at_depth(d: float) -> Point3D:
    """An object on the table, d inside its +x edge."""
    return Point3D(0.5 - d, 0.0, 0.84)


def test_srs_takes_the_robots_bearing_when_it_is_free() -> None:
    pose = srs_pose(at_depth(0.05), EAST, Obstacles([TABLE]), [], SIM)
    assert math.isclose(pose.x, 0.45 + SRS_RADII[0]) and abs(pose.y) < 1e-9
    assert math.isclose(pose.yaw, working_heading(pose.x, pose.y, 0.45, 0.0, SIM), abs_tol=1e-9)


def test_srs_turns_counter_clockwise_to_the_first_free_candidate() -> None:
    obj = at_depth(0.05)
    south_east = Pose2D(obj.x + 3 * math.cos(math.radians(-60)), 3 * math.sin(math.radians(-60)))
    pose = srs_pose(obj, south_east, Obstacles([TABLE]), [], SIM)
    assert math.isclose(math.hypot(pose.x - obj.x, pose.y - obj.y), SRS_RADII[0])
    assert math.isclose(math.degrees(math.atan2(pose.y - obj.y, pose.x - obj.x)), -25.0)
    assert Obstacles([TABLE]).clearance(pose.x, pose.y) >= SRS_CLEARANCE


def test_srs_falls_back_to_the_wider_circle_then_gives_up() -> None:
    obj = at_depth(0.18)
    pose = srs_pose(obj, EAST, Obstacles([TABLE]), [], SIM)
    assert math.isclose(math.hypot(pose.x - obj.x, pose.y - obj.y), SRS_RADII[1])
    with pytest.raises(NoCollisionFreePose):
        srs_pose(at_depth(0.3), EAST, Obstacles([TABLE]), [], SIM)


def test_naive_stands_out_from_the_nearest_edge_facing_away() -> None:
    pose = naive_pose(Point3D(0.3, 0.1, 0.84), TABLE, SIM)
    assert math.isclose(pose.x, 0.5 + NAIVE_STANDOFF) and math.isclose(pose.y, 0.1)
    assert math.isclose(pose.yaw % 360.0, 0.0, abs_tol=1e-9)
    turned = naive_pose(Point3D(0.2, 0.1, 0.84), Box("Turned", 0.0, 0.0, 90.0, 1.0, 0.6, 0.74), SIM)
    assert math.isclose(turned.x, 0.3 + NAIVE_STANDOFF) and math.isclose(turned.y, 0.1)
    assert math.isclose(turned.yaw % 360.0, 0.0, abs_tol=1e-9)


def test_sampler_keeps_the_most_robust_of_the_best() -> None:
    obj, centre = Point3D(0.0, 0.0, 0.84), (0.8, 0.0)
    pose = sampled_pose(obj, EAST, lambda ps: [4 if math.dist((p.x, p.y), centre) < 0.15 else 1 for p in ps], np.random.default_rng(3), 1000, SIM)
    assert math.dist((pose.x, pose.y), centre) < 0.08
    assert math.isclose(pose.yaw, working_heading(pose.x, pose.y, 0.0, 0.0, SIM), abs_tol=1e-9)


def test_sampler_breaks_ties_towards_the_robot_and_fails_when_nothing_scores() -> None:
    obj = Point3D(0.0, 0.0, 0.84)
    pose = sampled_pose(obj, EAST, lambda ps: [4] * len(ps), np.random.default_rng(4), 1000, SIM)
    assert math.dist((pose.x, pose.y), (SAMPLED_RADII[1], 0.0)) < 0.15
    with pytest.raises(NoCollisionFreePose):
        sampled_pose(obj, EAST, lambda ps: [0] * len(ps), np.random.default_rng(5), 100, SIM)
