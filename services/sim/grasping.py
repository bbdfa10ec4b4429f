"""Grasp checks: the four grasp types of thesis 3.1.1, solved by PyBullet IK and checked for collisions.

No physics stepping: IK, a reset of the joint states, forward kinematics, one collision detection pass.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pybullet as p

from services.sim.robot import ARM_READY, Robot

GraspType = Literal["front", "top", "left", "right"]
GRASP_TYPES: tuple[GraspType, ...] = ("front", "top", "left", "right")
SIDE_PITCH = math.radians(20.0)
POSITION_TOL = 0.01
ANGLE_TOL = math.radians(5.0)
PENETRATION = -0.001
IK_ROUNDS = 4
REACH_SLACK = 1e-6
"""Metres added to the wrist's reach bound against rounding: the bound only skips IK that cannot succeed."""


@dataclass(frozen=True)
class GraspCheck:
    """Outcome of one grasp type: the arm configuration if feasible, else why not."""

    grasp_type: GraspType
    ok: bool
    reason: str
    joints: tuple[float, ...] = ()


def _quaternion(m: np.ndarray) -> tuple[float, float, float, float]:
    """A rotation matrix as an (x, y, z, w) quaternion (Shepperd's method)."""
    t = float(np.trace(m))
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        return ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4.0)
    i = int(np.argmax(np.diag(m)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = s / 4.0
    q[j] = (m[j, i] + m[i, j]) / s
    q[k] = (m[k, i] + m[i, k]) / s
    q[3] = (m[k, j] - m[j, k]) / s
    return (q[0], q[1], q[2], q[3])


def _frame(approach: np.ndarray, closing: np.ndarray) -> tuple[float, float, float, float]:
    """Gripper orientation: z along the approach, y along the finger closing direction."""
    z = approach / np.linalg.norm(approach)
    y = closing - z * closing.dot(z)
    y /= np.linalg.norm(y)
    return _quaternion(np.column_stack([np.cross(y, z), y, z]))


def grasp_orientation(grasp_type: GraspType, obj: tuple[float, float, float], base_xy: tuple[float, float]) -> tuple[float, float, float, float]:
    """Gripper orientation for a grasp type: top from above; front, left, right horizontal-ish (pitched down)
    from the base side, the object's left and its right as the base sees it (eqs 3.1-3.5)."""
    u = np.array([obj[0] - base_xy[0], obj[1] - base_xy[1], 0.0])
    u /= np.linalg.norm(u)
    left = np.array([-u[1], u[0], 0.0])
    up = np.array([0.0, 0.0, 1.0])
    if grasp_type == "top":
        return _frame(-up, left)
    heading = {"front": u, "left": -left, "right": left}[grasp_type]
    return _frame(heading * math.cos(SIDE_PITCH) - up * math.sin(SIDE_PITCH), np.cross(up, heading))


class GraspSolver:
    """IK plus collision check of the robot's arm against everything but the target."""

    def __init__(self, robot: Robot, names: dict[int, str]) -> None:
        self.robot = robot
        self.names = names
        fingers = [0.0, 0.0]
        self.lower = robot.lower + fingers
        self.upper = robot.upper + [robot.finger_travel] * 2
        self.ranges = [h - lo for lo, h in zip(self.lower, self.upper, strict=True)]
        self.shoulder, self.wrist, self.reach = self._wrist_geometry()

    def _wrist_geometry(self) -> tuple[np.ndarray, np.ndarray, float]:
        """The arm's shoulder (joint 2's origin, on joint 1's axis) in the base frame, the gripper frame's offset from
        the wrist centre (joint 6's origin, on joint 7's axis) in the gripper frame, and the most the wrist centre can
        be from the shoulder (the sum of the rigid offsets between the joint origins): none depends on the arm's
        configuration (services/sim/tests/test_grasping.py checks it)."""
        r = self.robot
        base = r.base_pose()
        c, s = math.cos(math.radians(base.yaw)), math.sin(math.radians(base.yaw))
        origins = [np.array(r.link_pose(j)[0]) for j in r.arm_joints[1:6]]
        rel = origins[0] - np.array([base.x, base.y, 0.0])
        shoulder = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], rel[2]])
        grip_pos, grip_orn = r.link_pose(r.gripper)
        frame = np.array(p.getMatrixFromQuaternion(grip_orn)).reshape(3, 3)
        reach = sum(float(np.linalg.norm(b - a)) for a, b in zip(origins, origins[1:]))
        return shoulder, frame.T @ (np.array(grip_pos) - origins[-1]), reach

    def may_reach(self, bases: np.ndarray, obj: tuple[float, float, float], types: Sequence[GraspType]) -> np.ndarray:
        """For base poses (rows x, y, yaw in degrees) and grasp types, whether ik() could meet the tolerances: the
        wrist centre that the type's orientation puts behind the object (grasp_orientation) lies within the arm's
        reach of its shoulder, with the slack the tolerances leave. False only where the IK cannot succeed, so
        check() is spared there and every answer stays as it was."""
        x, y, yaw = bases[:, 0], bases[:, 1], np.radians(bases[:, 2])
        c, s = np.cos(yaw), np.sin(yaw)
        shoulder = np.stack([x + c * self.shoulder[0] - s * self.shoulder[1], y + s * self.shoulder[0] + c * self.shoulder[1],
                             np.full_like(x, self.shoulder[2])], axis=1)
        toward = np.stack([obj[0] - x, obj[1] - y], axis=1)
        ux, uy = (toward / np.linalg.norm(toward, axis=1, keepdims=True)).T
        level = {"front": (ux, uy), "left": (uy, -ux), "right": (-uy, ux)}
        slack = POSITION_TOL + 2.0 * math.sin(ANGLE_TOL / 2.0) * float(np.linalg.norm(self.wrist)) + float(np.linalg.norm(self.wrist[:2])) + REACH_SLACK
        out = np.empty((len(bases), len(types)), dtype=bool)
        for k, t in enumerate(types):
            if t == "top":
                approach = np.tile([0.0, 0.0, -1.0], (len(bases), 1))
            else:
                hx, hy = level[t]
                approach = np.stack([hx * math.cos(SIDE_PITCH), hy * math.cos(SIDE_PITCH), np.full_like(hx, -math.sin(SIDE_PITCH))], axis=1)
            centre = np.asarray(obj) - self.wrist[2] * approach
            out[:, k] = np.linalg.norm(centre - shoulder, axis=1) <= self.reach + slack
        return out

    def ik(self, pos: tuple[float, float, float], orn: tuple[float, float, float, float], seed: tuple[float, ...] = ARM_READY, rounds: int = IK_ROUNDS) -> tuple[tuple[float, ...], float, float]:
        """Arm configuration reaching the gripper pose from `seed` (its rest pose too, so that nearby targets give
        nearby configurations), with its position (m) and angle (rad) errors; leaves the arm there, fingers open."""
        r, c = self.robot, self.robot.client
        r.set_arm(seed)
        r.set_fingers(0.0)
        q: tuple[float, ...] = tuple(seed)
        err = ang = math.inf
        rest = list(seed) + [0.0, 0.0]
        for _ in range(rounds):
            q = tuple(p.calculateInverseKinematics(r.body, r.gripper, pos, orn, self.lower, self.upper, self.ranges, rest, maxNumIterations=60, residualThreshold=1e-4, physicsClientId=c))[:7]
            r.set_arm(q)
            got_pos, got_orn = r.link_pose(r.gripper)
            err = float(np.linalg.norm(np.subtract(got_pos, pos)))
            w = p.getDifferenceQuaternion(got_orn, orn, physicsClientId=c)[3]
            ang = 2.0 * math.acos(min(1.0, abs(w)))
            if err < POSITION_TOL and ang < ANGLE_TOL:
                break
        return q, err, ang

    def within_limits(self, q: tuple[float, ...]) -> bool:
        """Whether an arm configuration respects the joint limits."""
        return all(lo - 1e-6 <= v <= hi + 1e-6 for v, lo, hi in zip(q, self.robot.lower, self.robot.upper, strict=True))

    def collision(self, ignore: frozenset[int] = frozenset(), held: int | None = None) -> str | None:
        """Name of what the arm penetrates in the current configuration (itself included), else None; `held`
        (the object being grasped) may touch the fingers only."""
        r, c = self.robot, self.robot.client
        p.performCollisionDetection(physicsClientId=c)
        for cp in p.getContactPoints(bodyA=r.body, physicsClientId=c):
            other, la, lb, depth = cp[2], cp[3], cp[4], cp[8]
            if depth > PENETRATION or other in ignore or (other == held and la in r.fingers):
                continue
            if other == r.body:
                if max(la, lb) < r.first_arm_link or (min(la, lb) >= r.first_arm_link and abs(la - lb) <= 1):
                    continue
                return "the robot itself"
            if la >= r.first_arm_link:
                return self.names.get(other, f"body {other}")
        return None

    def check(self, grasp_type: GraspType, obj: tuple[float, float, float], target: int | None = None) -> GraspCheck:
        """Whether the arm reaches the object at `obj` with this grasp type, collision-free against everything but
        the target (the final configuration only, as the thesis's Ch. 3 grasping simulation checks it; the grasp
        itself is a motion, grasp_motion.py); leaves the arm there."""
        base = self.robot.base_pose()
        orn = grasp_orientation(grasp_type, obj, (base.x, base.y))
        q, err, ang = self.ik(obj, orn)
        if err >= POSITION_TOL or ang >= ANGLE_TOL:
            return GraspCheck(grasp_type, False, f"no IK solution (gripper {err * 100:.1f} cm, {math.degrees(ang):.0f} deg off)")
        if not self.within_limits(q):
            return GraspCheck(grasp_type, False, "IK solution beyond joint limits")
        hit = self.collision(frozenset() if target is None else frozenset({target}))
        if hit is not None:
            return GraspCheck(grasp_type, False, f"arm collides with {hit}")
        return GraspCheck(grasp_type, True, "ok", tuple(q))
