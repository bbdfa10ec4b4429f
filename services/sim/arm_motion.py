"""Collision-checked arm paths: joint-space moves in steps of at most 2 degrees a joint and straight gripper
lines in steps of at most 1 cm (each split further until no joint moves more than 2 degrees), with the
arm, and an object it carries, checked for collisions at every step, not only at the end.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from services.sim.grasping import ANGLE_TOL, PENETRATION, POSITION_TOL, GraspSolver

JOINT_STEP = math.radians(2.0)
CART_STEP = 0.01
FLIP = math.radians(30.0)
"""A joint jump between two 1 cm steps larger than this is the IK switching branches: no straight line."""
Config = tuple[float, ...]
Transform = tuple[tuple[float, float, float], tuple[float, float, float, float]]


class Blocked(Exception):
    """A path that cannot be followed: what stops it and where along it."""

    def __init__(self, what: str, where: str) -> None:
        super().__init__(f"{what} {where}")
        self.what = what
        self.where = where


@dataclass(frozen=True)
class Carried:
    """An object held in the gripper while a path is checked: its body and its pose in the gripper frame."""

    body: int
    grip: Transform


def joint_travel(path: Sequence[Config]) -> float:
    """The largest total rotation (rad) any joint makes along a path."""
    if len(path) < 2:
        return 0.0
    steps = np.abs(np.diff(np.array(path), axis=0))
    return float(steps.sum(axis=0).max())


class ArmPaths:
    """Plans and checks arm paths for one robot in its world (`names` maps bodies to names for the reasons)."""

    def __init__(self, solver: GraspSolver) -> None:
        self.solver = solver
        self.robot = solver.robot

    def _hit(self, ignore: frozenset[int], carried: Carried | None, held: int | None) -> str | None:
        """What the arm (or the carried object) penetrates in the current configuration, else None."""
        hit = self.solver.collision(ignore | ({carried.body} if carried else frozenset()), held)
        if hit is not None or carried is None:
            return hit
        r, c = self.robot, self.robot.client
        pos, orn = p.multiplyTransforms(*r.link_pose(r.gripper), *carried.grip)
        p.resetBasePositionAndOrientation(carried.body, pos, orn, physicsClientId=c)
        p.performCollisionDetection(physicsClientId=c)
        for cp in p.getContactPoints(bodyA=carried.body, physicsClientId=c):
            other, link, depth = cp[2], cp[4], cp[8]
            if depth > PENETRATION or other in ignore:
                continue
            if other == r.body and link >= r.first_arm_link:
                continue
            name = "the robot's body" if other == r.body else self.solver.names.get(other, f"body {other}")
            return f"the carried object hits {name}"
        return None

    def check(self, q: Config, ignore: frozenset[int] = frozenset(), carried: Carried | None = None, held: int | None = None) -> str | None:
        """Put the arm at q and say what it collides with, else None (`held` may touch the fingers)."""
        self.robot.set_arm(q)
        return self._hit(ignore, carried, held)

    def joints(self, a: Config, b: Config, ignore: frozenset[int] = frozenset(), carried: Carried | None = None) -> list[Config]:
        """The straight joint-space path from a to b (a excluded), every step checked; Blocked with what it hits."""
        qa, qb = np.array(a), np.array(b)
        n = max(1, math.ceil(float(np.abs(qb - qa).max()) / JOINT_STEP - 1e-9))
        path = []
        for k in range(1, n + 1):
            q = tuple(float(v) for v in qa + (qb - qa) * k / n)
            hit = self.check(q, ignore, carried)
            if hit is not None:
                raise Blocked(hit, f"{100 * k // n}% of the way")
            path.append(q)
        return path

    def line(self, start: Config, goal: tuple[float, float, float], orn: tuple[float, float, float, float],
             ignore: frozenset[int] = frozenset(), carried: Carried | None = None) -> list[Config]:
        """The gripper from where `start` puts it straight to `goal` at orientation `orn` (start excluded), IK at
        every 1 cm seeded by the step before."""
        self.robot.set_arm(start)
        origin = np.array(self.robot.link_pose(self.robot.gripper)[0])
        length = float(np.linalg.norm(np.subtract(goal, origin)))
        n = max(1, math.ceil(length / CART_STEP - 1e-9))
        path: list[Config] = []
        prev = start
        for k in range(1, n + 1):
            target = tuple(float(v) for v in origin + (np.array(goal) - origin) * k / n)
            q, err, ang = self.solver.ik(target, orn, prev, rounds=2)  # type: ignore[arg-type]
            if err >= POSITION_TOL or ang >= ANGLE_TOL or not self.solver.within_limits(q):
                raise Blocked("no IK", f"{100 * k * length / n:.0f} cm along the line")
            jump = float(np.abs(np.subtract(q, prev)).max())
            if jump > FLIP:
                raise Blocked("the arm would flip", f"{100 * k * length / n:.0f} cm along the line")
            try:
                steps = self.joints(prev, q, ignore, carried)  # one step unless a joint turns more than 2 degrees
            except Blocked as exc:
                raise Blocked(exc.what, f"{100 * k * length / n:.0f} cm along the line") from exc
            path += steps
            prev = q
        return path
