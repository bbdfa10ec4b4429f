"""What the sensor head sees: objects inside its camera frustum and in line of sight (a PyBullet ray)."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from services.sim.robot import Robot

FOV_DEG = 45.0
MAX_RANGE = 3.0


def in_frustum(robot: Robot, point: tuple[float, float, float]) -> bool:
    """Whether a point lies inside the square camera frustum (FOV_DEG both ways) within MAX_RANGE."""
    pos, orn = robot.link_pose(robot.sensor)
    m = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    v = m.T @ (np.asarray(point) - np.asarray(pos))
    if v[0] <= 0 or np.linalg.norm(v) > MAX_RANGE:
        return False
    half = math.radians(FOV_DEG / 2)
    return abs(math.atan2(v[1], v[0])) <= half and abs(math.atan2(v[2], v[0])) <= half


def line_of_sight(robot: Robot, point: tuple[float, float, float], body: int) -> bool:
    """Whether the ray from the sensor to the point hits `body` first."""
    pos, _ = robot.link_pose(robot.sensor)
    hit = p.rayTest(pos, point, physicsClientId=robot.client)[0]
    return hit[0] == body


def visible(robot: Robot, point: tuple[float, float, float], body: int) -> bool:
    """In the frustum and in line of sight."""
    return in_frustum(robot, point) and line_of_sight(robot, point, body)
