"""The Care-O-bot-like robot in PyBullet: load the URDF, place the base, set and read the arm."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import pybullet as p
import pybullet_data

from shared.geometry import Pose2D
from shared.profile import load_profile

URDF = Path(__file__).parent / "robot" / "cob_sim.urdf"
BASE_RADIUS = load_profile("sim").base_radius
"""The base's footprint radius, from the simulated robot's profile (the URDF's base cylinder, tests/test_profile_base.py)."""
ARM_READY = (0.0, 0.5, 0.0, -1.9, 0.0, 1.0, 0.0)
ARM_PARK = (-1.57, 2.0, 0.0, -2.0, 0.0, 0.0, 0.0)
"""Folded at the side for driving and looking (out of the camera's view behind the base)."""
ARM_UP = (0.0,) * 7
"""Straight up over the arm's mount, inside the base's footprint."""
ARM_CARRY = (0.0, -0.2, 0.0, -2.1, 0.0, 1.5, 0.0)
"""Over the back of the base, gripper down at 0.96 m: where a grasp starts from and carries the object back to."""
ARM_CARRY_HIGH = (0.0, -0.2, 0.0, -0.8, 0.0, 1.9, 0.0)
"""The gripper at 1.46 m over the back of the base: for an object that would hang into the furniture from ARM_CARRY."""


def _link_indices(body: int, client: int) -> dict[str, int]:
    """Link name -> link index of a multibody."""
    return {p.getJointInfo(body, j, physicsClientId=client)[12].decode(): j for j in range(p.getNumJoints(body, physicsClientId=client))}


class Robot:
    """Handle on the robot body: its arm joints, gripper frame, sensor frame and tray."""

    def __init__(self, client: int) -> None:
        self.client = client
        text = URDF.read_text().replace('filename="pybullet_data/', f'filename="{pybullet_data.getDataPath()}/')
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / URDF.name
            path.write_text(text)
            flags = p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS
            self.body = p.loadURDF(str(path), useFixedBase=True, flags=flags, physicsClientId=client)
        links = _link_indices(self.body, client)
        self.arm_joints = [j for j in range(p.getNumJoints(self.body, physicsClientId=client)) if p.getJointInfo(self.body, j, physicsClientId=client)[2] == p.JOINT_REVOLUTE]
        self.fingers = [links["finger_left"], links["finger_right"]]
        self.hand = links["hand"]
        self.gripper = links["gripper_frame"]
        self.sensor = links["sensor"]
        self.tray = links["tray"]
        self.first_arm_link = min(self.arm_joints)
        info = [p.getJointInfo(self.body, j, physicsClientId=client) for j in self.arm_joints]
        self.lower = [i[8] for i in info]
        self.upper = [i[9] for i in info]
        self.finger_travel = p.getJointInfo(self.body, self.fingers[0], physicsClientId=client)[9]
        self.set_arm(ARM_PARK)
        self.set_fingers(0.0)

    def set_base(self, pose: Pose2D) -> None:
        """Put the base at a floor pose (kinematic: no dynamics)."""
        orn = p.getQuaternionFromEuler((0.0, 0.0, math.radians(pose.yaw)))
        p.resetBasePositionAndOrientation(self.body, (pose.x, pose.y, 0.0), orn, physicsClientId=self.client)

    def base_pose(self) -> Pose2D:
        """The base's true floor pose."""
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return Pose2D(pos[0], pos[1], math.degrees(p.getEulerFromQuaternion(orn)[2]))

    def set_arm(self, q: tuple[float, ...] | list[float]) -> None:
        """Reset the seven arm joints to q."""
        for j, v in zip(self.arm_joints, q, strict=True):
            p.resetJointState(self.body, j, v, physicsClientId=self.client)

    def set_fingers(self, closed: float) -> None:
        """Reset both fingers to `closed` metres in from fully open (0 = open)."""
        for j in self.fingers:
            p.resetJointState(self.body, j, closed, physicsClientId=self.client)

    def arm(self) -> tuple[float, ...]:
        """The seven arm joint positions now."""
        return tuple(s[0] for s in p.getJointStates(self.body, self.arm_joints, physicsClientId=self.client))

    def link_pose(self, link: int) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """World position and quaternion of a link frame, forward kinematics recomputed."""
        state = p.getLinkState(self.body, link, computeForwardKinematics=True, physicsClientId=self.client)
        return state[4], state[5]
