"""The PyBullet world of one scenario: furniture boxes, walls, round obstacles, objects and the robot."""

from __future__ import annotations

import math

import pybullet as p

from services.sim.materials import FINGER_PAD_FRICTION, PAD_SPIN, SURFACE_FRICTION, material
from services.sim.robot import Robot
from shared.environment import Environment, GraspableObject
from shared.geometry import Box, Point3D

WALL_THICKNESS = 0.05
WALL_HEIGHT = 2.2
CYLINDER_HEIGHT = 1.2


class World:
    """A PyBullet client holding one environment; body ids mapped back to names."""

    def __init__(self, env: Environment, gui: bool = False) -> None:
        self.env = env
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        self.names: dict[int, str] = {}
        self.objects: dict[str, int] = {}
        for f in env.furniture:
            self.add_box(f.box())
        for i, w in enumerate(env.walls):
            (ax, ay), (bx, by) = w.a, w.b
            yaw = math.degrees(math.atan2(by - ay, bx - ax))
            length = math.hypot(bx - ax, by - ay) + WALL_THICKNESS
            self.add_box(Box(f"wall{i}", (ax + bx) / 2, (ay + by) / 2, yaw, length, WALL_THICKNESS, WALL_HEIGHT))
        for i, c in enumerate(env.cylinders):
            shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=c.r, height=CYLINDER_HEIGHT, physicsClientId=self.client)
            body = p.createMultiBody(0, shape, basePosition=(c.x, c.y, CYLINDER_HEIGHT / 2), physicsClientId=self.client)
            self.names[body] = f"cylinder{i}"
        self.robot = self.add_robot("robot")

    def add_robot(self, name: str) -> Robot:
        """A robot body (a fleet has several in one world), its finger pads' friction set, named `name`."""
        robot = Robot(self.client)
        for finger in robot.fingers:
            p.changeDynamics(robot.body, finger, lateralFriction=FINGER_PAD_FRICTION, spinningFriction=PAD_SPIN, physicsClientId=self.client)
        self.names[robot.body] = name
        return robot

    def add_box(self, box: Box, base_z: float = 0.0) -> int:
        """A static box from the floor (or base_z) up to its top height h."""
        half = (box.l / 2, box.w / 2, (box.h - base_z) / 2)
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=(0.7, 0.55, 0.35, 1), physicsClientId=self.client)
        orn = p.getQuaternionFromEuler((0, 0, math.radians(box.yaw)))
        body = p.createMultiBody(0, shape, visual, (box.x, box.y, (box.h + base_z) / 2), orn, physicsClientId=self.client)
        p.changeDynamics(body, -1, lateralFriction=SURFACE_FRICTION, physicsClientId=self.client)
        self.names[body] = box.name
        return body

    def add_object(self, obj: GraspableObject, z: float) -> int:
        """An object box centred at altitude z: a dynamic body of its class's mass and friction (materials.py)."""
        half = (obj.l / 2, obj.w / 2, obj.h / 2)
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=(0.9, 0.9, 1.0, 1), physicsClientId=self.client)
        orn = p.getQuaternionFromEuler((0, 0, math.radians(obj.yaw)))
        stuff = material(obj.cls)
        body = p.createMultiBody(stuff.mass, shape, visual, (obj.x, obj.y, z), orn, physicsClientId=self.client)
        p.changeDynamics(body, -1, lateralFriction=stuff.friction, physicsClientId=self.client)
        self.names[body] = obj.name
        self.objects[obj.name] = body
        return body

    def object_position(self, name: str) -> Point3D:
        """Where object `name` truly is now."""
        pos, _ = p.getBasePositionAndOrientation(self.objects[name], physicsClientId=self.client)
        return Point3D(*pos)

    def move_object(self, name: str, pos: tuple[float, float, float], orn: tuple[float, float, float, float] = (0, 0, 0, 1)) -> None:
        """Teleport an object (carried in the gripper, put on the tray)."""
        p.resetBasePositionAndOrientation(self.objects[name], pos, orn, physicsClientId=self.client)

    def fix_object(self, name: str) -> None:
        """Make an object static (mass 0): what rides on the tray stays put when the physics is stepped."""
        p.changeDynamics(self.objects[name], -1, mass=0.0, physicsClientId=self.client)

    def remove_object(self, name: str) -> None:
        """Take an object out of the world (handed over to the user)."""
        self.remove_body(self.objects.pop(name))

    def remove_body(self, body: int) -> None:
        """Take a body out of the world."""
        self.names.pop(body)
        p.removeBody(body, physicsClientId=self.client)

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        p.disconnect(physicsClientId=self.client)
