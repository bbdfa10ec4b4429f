"""The grasp checks' wrist reach bound on the real robot model: the arm's geometry it rests on holds in every
configuration, and where it says a type cannot reach, the IK check indeed fails (so skipping it changes nothing)."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from services.sim.grasping import GRASP_TYPES, GraspSolver
from services.sim.world import World
from shared.environment import load_environment
from shared.geometry import Pose2D


@pytest.fixture(scope="module")
def world() -> World:
    w = World(load_environment("ipa-kitchen"))
    yield w
    w.close()


def test_the_shoulder_the_wrist_offset_and_the_reach_do_not_move_with_the_arm(world: World) -> None:
    robot, rng = world.robot, np.random.default_rng(0)
    solver = GraspSolver(robot, world.names)
    for _ in range(50):
        x, y = rng.uniform(-1.0, 1.0, 2)
        base = Pose2D(float(x), float(y), float(rng.uniform(-180.0, 180.0)))
        robot.set_base(base)
        robot.set_arm(tuple(rng.uniform(robot.lower, robot.upper)))
        c, s = math.cos(math.radians(base.yaw)), math.sin(math.radians(base.yaw))
        shoulder = np.array(robot.link_pose(robot.arm_joints[1])[0])
        wrist = np.array(robot.link_pose(robot.arm_joints[5])[0])
        grip, orn = robot.link_pose(robot.gripper)
        frame = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        sx, sy, sz = solver.shoulder
        assert np.allclose(shoulder, [base.x + c * sx - s * sy, base.y + s * sx + c * sy, sz], atol=1e-9)
        assert np.allclose(np.array(grip) - frame @ solver.wrist, wrist, atol=1e-9)
        assert np.linalg.norm(wrist - shoulder) <= solver.reach + 1e-9


def test_a_type_the_wrist_cannot_reach_fails_its_check(world: World) -> None:
    robot, rng = world.robot, np.random.default_rng(1)
    solver = GraspSolver(robot, world.names)
    obj = (0.0, 0.0, 0.9)
    r, a = rng.uniform(0.3, 1.3, 60), rng.uniform(0.0, 2.0 * math.pi, 60)
    bases = np.stack([r * np.cos(a), r * np.sin(a), np.degrees(a) + rng.uniform(-180.0, 180.0, 60)], axis=1)
    may = solver.may_reach(bases, obj, GRASP_TYPES)
    assert may.any() and not may.all(), "the sample has poses both in and out of the wrist's reach"
    for (x, y, yaw), row in zip(bases, may, strict=True):
        robot.set_base(Pose2D(float(x), float(y), float(yaw)))
        for t, reachable in zip(GRASP_TYPES, row, strict=True):
            check = solver.check(t, obj)
            assert reachable or not check.ok, (x, y, yaw, t)
