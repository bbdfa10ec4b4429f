"""A grasp as a motion: from the carry pose to a pre-grasp 10 cm back along the approach, a straight approach,
the fingers closing, a 5 cm lift and the retreat back along the approach to the carry pose.

Every segment is planned first, collision-checked along the way (arm_motion.py; the target may touch only at
the end of the approach), then run: the moves to the object kinematically, the close, lift and retreat with
PyBullet's physics stepped, the object held by finger friction alone (materials.py). The grasp holds only if
both fingers touch the object after the close, it rose with the lift and it is still in the fingers after the
retreat. A failure names its phase and why (Failed).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np
import pybullet as p

from services.sim.arm_motion import ArmPaths, Blocked, Carried, Config, Transform, joint_travel
from services.sim.grasping import ANGLE_TOL, PENETRATION, POSITION_TOL, GraspSolver, GraspType, grasp_orientation
from services.sim.robot import ARM_CARRY, ARM_CARRY_HIGH, ARM_UP, Robot
from services.sim.timing import TimeModel

T = TypeVar("T")
PREGRASPS = (0.10, 0.08, 0.12)
"""How far back along the approach the pre-grasp is, in the order tried (the first whose approach is free)."""
LIFT = 0.05
RETREAT_SHORT = 0.04
"""The shortest line back along the approach a retreat tries (after the 5 cm lift) before its joint move."""
HOVER = 0.15
"""How high above the pre-grasp the arm may come down from (and go up to on the retreat)."""
TOP_DEPTH = 0.03
"""A top grasp holds the object this far below its top (the fingers reach 2.5 cm further down)."""
GRIP_FORCE = 60.0
FINGER_SPEED = 0.1
PHYSICS_DT = 1.0 / 240.0
CLOSE_STEPS = 120
SETTLE_STEPS = 30
LINE_STEPS = 16
"""Physics steps per 1 cm waypoint of a line (lift, retreat): 15 cm/s."""
JOINT_STEPS = 8
"""Physics steps per 2 degree waypoint of a joint move: 1 rad/s."""
HELD_RISE = 0.04
"""The object must rise at least this much of the 5 cm lift to count as lifted."""
SLIP = 0.05
"""How far the object may shift in the gripper during the retreat and still count as held."""
ARM_FORCE = 500.0


PLANNED = ("grasp pose", "approach", "to pre-grasp", "lift", "retreat")
"""The phases a plan is checked in, in order: a failure later in the list got further."""


def furthest(phases: Sequence[str]) -> str:
    """Of the phases the grasp types' plans failed in, the one that got furthest (for the reports)."""
    return max(phases, key=PLANNED.index) if phases else ""


@dataclass(frozen=True)
class Phase:
    """One phase done: its name, its duration in the sim's time model and what happened."""

    name: str
    duration_s: float
    detail: str


class Failed(Exception):
    """A grasp that failed in `phase` for `reason`, after the phases done (their time is spent)."""

    def __init__(self, grasp_type: GraspType, phase: str, reason: str, done: Sequence[Phase] = ()) -> None:
        super().__init__(f"{grasp_type}: {phase}: {reason}")
        self.grasp_type = grasp_type
        self.phase = phase
        self.reason = reason
        self.done = list(done)


@dataclass
class Plan:
    """A checked grasp motion: the joint paths of its segments and the gripper poses between them."""

    grasp_type: GraspType
    target: tuple[float, float, float]
    orn: tuple[float, float, float, float]
    pregrasp: float
    to_pregrasp: list[Config]
    approach: list[Config]
    lift: list[Config] = field(default_factory=list)
    back: list[Config] = field(default_factory=list)
    back_length: float = 0.0
    retreat: list[Config] = field(default_factory=list)


def grasp_point(grasp_type: GraspType, centre: tuple[float, float, float], height: float) -> tuple[float, float, float]:
    """Where the gripper frame goes: the object's centre for a side grasp, TOP_DEPTH under its top for a top grasp."""
    if grasp_type == "top":
        return (centre[0], centre[1], centre[2] + max(0.0, height / 2 - TOP_DEPTH))
    return centre


def along(point: tuple[float, float, float], axis: np.ndarray, distance: float) -> tuple[float, float, float]:
    """The point `distance` metres from `point` along a unit axis."""
    x, y, z = (float(v) for v in np.asarray(point) + distance * axis)
    return x, y, z


def approach_axis(orn: tuple[float, float, float, float]) -> np.ndarray:
    """The gripper's approach direction (its z axis) for an orientation."""
    return np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]


class GraspMotion:
    """Plans and runs grasp motions of one robot on one target body."""

    def __init__(self, robot: Robot, names: dict[int, str], body: int, height: float, carry: Config = ARM_CARRY, grip_force: float = GRIP_FORCE) -> None:
        self.robot = robot
        self.grip_force = grip_force
        self.solver = GraspSolver(robot, names)
        self.paths = ArmPaths(self.solver)
        self.body = body
        self.height = height
        self.carry = carry

    def _object_pose(self) -> Transform:
        """The target's pose now."""
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.robot.client)
        return pos, orn

    def plan(self, grasp_type: GraspType, at: tuple[float, float, float] | None = None) -> Plan:
        """Plan and check every segment of a grasp of the target with this type, the object taken to be `at`
        (default: where it is); Failed names the phase. Leaves the arm and the object where they were."""
        obj_pos, obj_orn = self._object_pose()
        start = self.robot.arm()
        base = self.robot.base_pose()
        centre = obj_pos if at is None else at
        orn = grasp_orientation(grasp_type, centre, (base.x, base.y))
        target = grasp_point(grasp_type, centre, self.height)
        axis = approach_axis(orn)
        try:
            q_grasp, err, ang = self.solver.ik(target, orn)
            if err >= POSITION_TOL or ang >= ANGLE_TOL:
                raise Failed(grasp_type, "grasp pose", f"no IK solution for the grasp (gripper {err * 100:.1f} cm, {math.degrees(ang):.0f} deg off)")
            if not self.solver.within_limits(q_grasp):
                raise Failed(grasp_type, "grasp pose", "the grasp is beyond the joint limits")
            hit = self.paths.check(q_grasp, held=self.body)
            if hit is not None:
                raise Failed(grasp_type, "grasp pose", f"the arm collides with {hit} at the grasp")
            backwards, distance = self._approach(grasp_type, q_grasp, target, orn, axis)
            pre = along(target, axis, -distance)
            plan = Plan(grasp_type, target, orn, distance, [], backwards[-2::-1] + [q_grasp])
            plan.to_pregrasp = self._segment(grasp_type, "to pre-grasp", lambda: self._to_pregrasp(start, backwards[-1], pre, orn))
            self.robot.set_arm(q_grasp)
            gripper = self.robot.link_pose(self.robot.gripper)
            held = Carried(self.body, p.multiplyTransforms(*p.invertTransform(*gripper), obj_pos, obj_orn))
            up = (target[0], target[1], target[2] + LIFT)
            plan.lift = self._segment(grasp_type, "lift", lambda: self.paths.line(q_grasp, up, orn, carried=held))
            plan.back_length, plan.back, plan.retreat = self._segment(grasp_type, "retreat", lambda: self._retreat(plan.lift[-1], up, orn, axis, distance, held))
            return plan
        finally:
            p.resetBasePositionAndOrientation(self.body, obj_pos, obj_orn, physicsClientId=self.robot.client)
            self.robot.set_arm(start)
            self.robot.set_fingers(0.0)

    def _approach(self, grasp_type: GraspType, q_grasp: Config, target: tuple[float, float, float], orn: tuple[float, float, float, float], axis: np.ndarray) -> tuple[list[Config], float]:
        """The approach line planned backwards from the grasp (so that it ends exactly there) to the first pre-grasp
        distance of PREGRASPS whose line is free, and that distance; Failed with the first distance's reason."""
        first: Failed | None = None
        for distance in PREGRASPS:
            pre = along(target, axis, -distance)
            try:
                return self._segment(grasp_type, "approach", lambda: self.paths.line(q_grasp, pre, orn)), distance  # noqa: B023
            except Failed as exc:
                first = first or exc
        assert first is not None
        raise first

    def _to_pregrasp(self, start: Config, q_pre: Config, pre: tuple[float, float, float], orn: tuple[float, float, float, float]) -> list[Config]:
        """Unfold to the carry pose, then to the pre-grasp straight in joint space, else down onto it from HOVER
        above (a straight vertical line); Blocked with the direct path's reason if neither is free."""
        unfold = self._unfold(start)
        try:
            return unfold + self.paths.joints(self.carry, q_pre)
        except Blocked as direct:
            try:
                up = self.paths.line(q_pre, (pre[0], pre[1], pre[2] + HOVER), orn)
                return unfold + self.paths.joints(self.carry, up[-1]) + up[-2::-1] + [q_pre]
            except Blocked:
                raise direct from None

    def _unfold(self, start: Config) -> list[Config]:
        """From the arm's configuration to the carry pose: straight in joint space, else straightened up first
        (its base joint kept, so it rises where it is), turned upright inside the base's footprint and bent back
        to the carry pose; what the arm touches at the start is left out of the check (_touching)."""
        if start == self.carry:
            return []
        ignore = self._touching(start)
        try:
            return self.paths.joints(start, self.carry, ignore)
        except Blocked as direct:
            try:
                raised = (start[0], *ARM_UP[1:])
                return self.paths.joints(start, raised, ignore) + self.paths.joints(raised, ARM_UP) + self.paths.joints(ARM_UP, self.carry)
            except Blocked:
                raise direct from None

    def _touching(self, q: Config) -> frozenset[int]:
        """The bodies the arm already touches in configuration q (the folded arm may reach past the base's
        footprint): an unfold from there moves away from them, so its check leaves them out."""
        self.robot.set_arm(q)
        p.performCollisionDetection(physicsClientId=self.robot.client)
        r = self.robot
        return frozenset(cp[2] for cp in p.getContactPoints(bodyA=r.body, physicsClientId=r.client) if cp[3] >= r.first_arm_link and cp[2] != r.body and cp[8] <= PENETRATION)

    def _retreat(self, q: Config, up: tuple[float, float, float], orn: tuple[float, float, float, float], axis: np.ndarray,
                 distance: float, held: Carried) -> tuple[float, list[Config], list[Config]]:
        """Back along the approach by the pre-grasp distance (else by less: the lift has already taken the object
        off the surface) and on to a carry pose: the line's length and both paths; Blocked with the full line's
        reason if none works."""
        first: Blocked | None = None
        for back in (distance, RETREAT_SHORT):
            end = along(up, axis, -back)
            try:
                line = self.paths.line(q, end, orn, carried=held)
                return back, line, self._to_carry(line[-1], end, orn, held)
            except Blocked as exc:
                first = first or exc
        assert first is not None
        raise first

    def _to_carry(self, q: Config, at: tuple[float, float, float], orn: tuple[float, float, float, float], held: Carried) -> list[Config]:
        """From the end of the retreat line back to a carry pose with the object: the carry pose, else the high one
        (an object held from the top hangs low), each straight in joint space, else first straight up HOVER;
        Blocked with the first path's reason if none is free."""
        first: Blocked | None = None
        for carry in (self.carry, ARM_CARRY_HIGH):
            try:
                return self.paths.joints(q, carry, carried=held)
            except Blocked as exc:
                first = first or exc
            try:
                up = self.paths.line(q, (at[0], at[1], at[2] + HOVER), orn, carried=held)
                return up + self.paths.joints(up[-1], carry, carried=held)
            except Blocked:
                pass
        assert first is not None
        raise first

    @staticmethod
    def _segment(grasp_type: GraspType, phase: str, make: Callable[[], T]) -> T:
        """Run one segment's planner, turning Blocked into Failed for the phase."""
        try:
            return make()
        except Blocked as exc:
            what = exc.what if exc.what.startswith(("no IK", "the arm would", "the carried")) else f"the arm collides with {exc.what}"
            raise Failed(grasp_type, phase, f"{what} {exc.where}") from exc

    # ---- execution ------------------------------------------------------------------------------

    def _contacts(self) -> int:
        """How many fingers touch the target."""
        r, c = self.robot, self.robot.client
        return sum(bool(p.getContactPoints(bodyA=r.body, bodyB=self.body, linkIndexA=f, physicsClientId=c)) for f in r.fingers)

    def _hold(self, q: Config, steps: int) -> None:
        """Drive the arm to q and keep squeezing, stepping the physics `steps` times."""
        r, c = self.robot, self.robot.client
        p.setJointMotorControlArray(r.body, r.arm_joints, p.POSITION_CONTROL, targetPositions=list(q), forces=[ARM_FORCE] * len(q), physicsClientId=c)
        for _ in range(steps):
            p.stepSimulation(physicsClientId=c)

    def _follow(self, path: Sequence[Config], steps: int) -> None:
        """Drive the arm along a path under physics, `steps` steps a waypoint."""
        for q in path:
            self._hold(q, steps)

    def _in_gripper(self) -> Transform:
        """The target's pose in the gripper frame now."""
        gripper = self.robot.link_pose(self.robot.gripper)
        return p.multiplyTransforms(*p.invertTransform(*gripper), *self._object_pose())

    def run(self, plan: Plan, time: TimeModel) -> tuple[list[Phase], Transform]:
        """Execute a checked plan; the phases done and the object's pose in the gripper, or Failed (object left
        where physics put it, arm in the carry pose)."""
        r, c = self.robot, self.robot.client
        phases = [
            Phase("to pre-grasp", time.arm_move(joint_travel(plan.to_pregrasp)), f"{math.degrees(joint_travel(plan.to_pregrasp)):.0f} deg of joint travel"),
            Phase("approach", time.arm_line(plan.pregrasp), f"{plan.pregrasp * 100:.0f} cm straight along the {plan.grasp_type} approach"),
        ]
        grasp_q = plan.approach[-1]
        r.set_arm(grasp_q)
        r.set_fingers(0.0)
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        for f in r.fingers:
            p.setJointMotorControl2(r.body, f, p.POSITION_CONTROL, targetPosition=r.finger_travel, force=self.grip_force, maxVelocity=FINGER_SPEED, physicsClientId=c)
        try:
            self._hold(grasp_q, CLOSE_STEPS)
            touching = self._contacts()
            phases.append(Phase("close", time.close_s, f"{touching} finger{'s' if touching != 1 else ''} on the object"))
            if touching < 2:
                raise Failed(plan.grasp_type, "close", "the fingers closed without holding the object" if touching == 0 else "only one finger touches the object", phases)
            z0 = self._object_pose()[0][2]
            self._follow(plan.lift, LINE_STEPS)
            self._hold(plan.lift[-1], SETTLE_STEPS)
            rise = self._object_pose()[0][2] - z0
            phases.append(Phase("lift", time.arm_line(LIFT), f"the object rose {rise * 100:.1f} cm"))
            if rise < HELD_RISE or self._contacts() < 2:
                raise Failed(plan.grasp_type, "lift", f"the object slipped on the lift (rose {rise * 100:.1f} of {LIFT * 100:.0f} cm)", phases)
            before = self._in_gripper()
            self._follow(plan.back, LINE_STEPS)
            self._follow(plan.retreat, JOINT_STEPS)
            self._hold(plan.retreat[-1], SETTLE_STEPS)
            after = self._in_gripper()
            shift = math.dist(before[0], after[0])
            phases.append(Phase("retreat", time.arm_line(plan.back_length) + time.arm_move(joint_travel([plan.back[-1], *plan.retreat])), f"the object shifted {shift * 100:.1f} cm in the fingers"))
            if self._contacts() < 2 or shift > SLIP:
                raise Failed(plan.grasp_type, "retreat", f"the object was dropped on the retreat (shifted {shift * 100:.1f} cm)", phases)
            return phases, after
        except Failed:
            r.set_arm(self.carry)
            r.set_fingers(0.0)
            for f in r.fingers:
                p.setJointMotorControl2(r.body, f, p.POSITION_CONTROL, targetPosition=0.0, force=self.grip_force, physicsClientId=c)
            raise
        finally:
            p.setJointMotorControlArray(r.body, r.arm_joints, p.VELOCITY_CONTROL, targetVelocities=[0.0] * 7, forces=[0.0] * 7, physicsClientId=c)
