"""What the simulator shows in Foxglove's 3D panel, as Foxglove messages built from the PyBullet world: the home
(walls, furniture as named boxes of their real height, round obstacles), the robot's body in its link frames, the
frames map -> base_link -> every link from PyBullet's link states, the objects and the person, the base pose, the
planned path and the driven trajectory. Frame names take a robot name (a fleet has one tree per robot)."""

from __future__ import annotations

import math
from typing import Any

import msgspec
import numpy as np
import pybullet as p

from services.sim.world import CYLINDER_HEIGHT, WALL_HEIGHT, WALL_THICKNESS, World
from shared.geometry import Pose2D
from shared.messages import foxglove as fg

MAP = "map"
WALL = fg.Color(0.75, 0.75, 0.78, 0.5)
FURNITURE = fg.Color(0.7, 0.55, 0.35, 0.9)
OBSTACLE = fg.Color(0.5, 0.5, 0.5, 0.9)
OBJECT = fg.Color(0.2, 0.45, 0.95, 1.0)
HUMAN = fg.Color(0.95, 0.75, 0.2, 0.9)
LABEL = fg.Color(1.0, 1.0, 1.0, 1.0)
ARM = fg.Color(1.0, 0.45, 0.1, 1.0)
HUMAN_HEIGHT = 1.7
ARM_LINK_RADIUS = 0.06


def frame(robot: str, name: str) -> str:
    """A frame of robot `robot` ("" for the only robot): base_link, or robot/base_link in a fleet."""
    return f"{robot}/{name}" if robot else name


def _pose(pos: tuple[float, ...], orn: tuple[float, ...]) -> fg.Pose:
    return fg.Pose(fg.Vector3(*map(float, pos)), fg.Quaternion(*map(float, orn)))


def _label(text: str, z: float) -> fg.TextPrimitive:
    return fg.TextPrimitive(fg.Pose.at(0.0, 0.0, z), True, 14.0, True, LABEL, text)


def _box(name: str, stamp: fg.Time, x: float, y: float, yaw: float, size: tuple[float, float, float], color: fg.Color,
         label: bool) -> fg.SceneEntity:
    """A box standing on the floor, its centre at (x, y), named (and labelled above its top)."""
    return fg.SceneEntity(timestamp=stamp, frame_id=MAP, id=name, metadata=[fg.KeyValuePair("height", f"{size[2]:.3f}")],
                          cubes=[fg.CubePrimitive(fg.Pose.at(0.0, 0.0, size[2] / 2), fg.Vector3(*size), color)],
                          texts=[_label(name, size[2] + 0.1)] if label else [])


def _placed(entity: fg.SceneEntity, x: float, y: float, yaw: float) -> fg.SceneEntity:
    """The entity with its primitives moved from the origin to (x, y, yaw) of the map."""
    c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    q = fg.Quaternion.yaw(yaw)

    def moved(pose: fg.Pose) -> fg.Pose:
        v = pose.position
        return fg.Pose(fg.Vector3(x + c * v.x - s * v.y, y + s * v.x + c * v.y, v.z), q)

    return fg.SceneEntity(timestamp=entity.timestamp, frame_id=entity.frame_id, id=entity.id, metadata=entity.metadata,
                          cubes=[fg.CubePrimitive(moved(b.pose), b.size, b.color) for b in entity.cubes],
                          texts=[fg.TextPrimitive(moved(t.pose), t.billboard, t.font_size, t.scale_invariant, t.color, t.text)
                                 for t in entity.texts])


def home(world: World, stamp_ns: int) -> fg.SceneUpdate:
    """The map: every wall, every piece of furniture (named, its real height) and every round obstacle."""
    t = fg.Time.of(stamp_ns)
    entities = []
    for f in world.env.furniture:
        entities.append(_placed(_box(f.name, t, 0.0, 0.0, 0.0, (f.l, f.w, f.h), FURNITURE, True), f.x, f.y, f.yaw))
    for i, w in enumerate(world.env.walls):
        (ax, ay), (bx, by) = w.a, w.b
        yaw = math.degrees(math.atan2(by - ay, bx - ax))
        size = (math.hypot(bx - ax, by - ay) + WALL_THICKNESS, WALL_THICKNESS, WALL_HEIGHT)
        entities.append(_placed(_box(f"wall{i}", t, 0.0, 0.0, 0.0, size, WALL, False), (ax + bx) / 2, (ay + by) / 2, yaw))
    for i, c in enumerate(world.env.cylinders):
        entities.append(fg.SceneEntity(timestamp=t, frame_id=MAP, id=f"cylinder{i}", cylinders=[fg.CylinderPrimitive(
            fg.Pose.at(c.x, c.y, CYLINDER_HEIGHT / 2), fg.Vector3(2 * c.r, 2 * c.r, CYLINDER_HEIGHT), 1.0, 1.0, OBSTACLE)]))
    return fg.SceneUpdate([fg.SceneEntityDeletion(t, 1, "")], entities)


class RobotView:
    """The robot's frames and body as Foxglove sees them, read from PyBullet."""

    def __init__(self, world: World, robot: str = "") -> None:
        self.world = world
        self.robot = robot
        body, client = world.robot.body, world.client
        self.links = {j: p.getJointInfo(body, j, physicsClientId=client)[12].decode() for j in range(p.getNumJoints(body, physicsClientId=client))}
        self.parent_offset = {p.getJointInfo(body, j, physicsClientId=client)[16]: p.getJointInfo(body, j, physicsClientId=client)[14]
                              for j in world.robot.arm_joints}

    def frames(self, stamp_ns: int, links: bool = True) -> fg.FrameTransforms:
        """map -> base_link and (with `links`) base_link -> every link, from the link states now."""
        t = fg.Time.of(stamp_ns)
        r = self.world.robot
        base_pos, base_orn = p.getBasePositionAndOrientation(r.body, physicsClientId=self.world.client)
        base = frame(self.robot, "base_link")
        out = [fg.FrameTransform(t, MAP, base, fg.Vector3(*map(float, base_pos)), fg.Quaternion(*map(float, base_orn)))]
        if links:
            inv = p.invertTransform(base_pos, base_orn)
            for j, name in self.links.items():
                pos, orn = p.multiplyTransforms(*inv, *r.link_pose(j))
                out.append(fg.FrameTransform(t, base, frame(self.robot, name), fg.Vector3(*pos), fg.Quaternion(*orn)))
        return fg.FrameTransforms(out)

    def body(self, stamp_ns: int) -> fg.SceneUpdate:
        """The robot's visual shapes, each locked to its link frame; the arm's links drawn as rods to the next joint."""
        t = fg.Time.of(stamp_ns)
        entities = []
        for shape in p.getVisualShapeData(self.world.robot.body, physicsClientId=self.world.client):
            link, kind, dims, pos, orn, rgba = shape[1], shape[2], shape[3], shape[5], shape[6], shape[7]
            name = "base_link" if link == -1 else self.links[link]
            e = fg.SceneEntity(timestamp=t, frame_id=frame(self.robot, name), id=f"robot/{name}", frame_locked=True)
            color = fg.Color(*map(float, rgba))
            if kind == p.GEOM_BOX:
                e = _with(e, cubes=[fg.CubePrimitive(_pose(pos, orn), fg.Vector3(*map(float, dims)), color)])
            elif kind == p.GEOM_CYLINDER:
                e = _with(e, cylinders=[fg.CylinderPrimitive(_pose(pos, orn), fg.Vector3(2 * dims[1], 2 * dims[1], dims[0]), 1.0, 1.0, color)])
            elif kind == p.GEOM_MESH and link in self.parent_offset:
                e = _with(e, cylinders=[_rod(self.parent_offset[link], ARM)])
            else:
                continue
            entities.append(e)
        return fg.SceneUpdate([fg.SceneEntityDeletion(t, 1, "")], entities)


def _with(e: fg.SceneEntity, **primitives: list[Any]) -> fg.SceneEntity:
    return msgspec.structs.replace(e, **primitives)


def _rod(to: tuple[float, float, float], color: fg.Color) -> fg.CylinderPrimitive:
    """A cylinder from the frame's origin to the point `to` of the frame (a link of the arm up to its child joint)."""
    v = np.asarray(to, dtype=float)
    length = float(np.linalg.norm(v))
    axis = np.cross([0.0, 0.0, 1.0], v / length) if length > 0 else np.zeros(3)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, float(v[2])) if length > 0 else 0.0
    q = (*(axis / s * math.sin(angle / 2)), math.cos(angle / 2)) if s > 1e-9 else (0.0, 0.0, 0.0, 1.0)
    mid = v / 2
    size = fg.Vector3(2 * ARM_LINK_RADIUS, 2 * ARM_LINK_RADIUS, max(length, ARM_LINK_RADIUS))
    return fg.CylinderPrimitive(_pose(tuple(mid), q), size, 1.0, 1.0, color)


def things(world: World, sizes: dict[str, tuple[float, float, float]], stamp_ns: int,
           human: tuple[float, float, float] | None) -> fg.SceneUpdate:
    """The objects where PyBullet has them (on furniture, in the hand, on the tray), named, and the person if any."""
    t = fg.Time.of(stamp_ns)
    entities = []
    for name, body in world.objects.items():
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=world.client)
        size = sizes[name]
        entities.append(fg.SceneEntity(
            timestamp=t, frame_id=MAP, id=name, cubes=[fg.CubePrimitive(_pose(pos, orn), fg.Vector3(*size), OBJECT)],
            texts=[fg.TextPrimitive(fg.Pose.at(pos[0], pos[1], pos[2] + size[2] / 2 + 0.08), True, 12.0, True, LABEL, name)]))
    if human is not None:
        x, y, r = human
        entities.append(fg.SceneEntity(timestamp=t, frame_id=MAP, id="human", cylinders=[fg.CylinderPrimitive(
            fg.Pose.at(x, y, HUMAN_HEIGHT / 2), fg.Vector3(2 * r, 2 * r, HUMAN_HEIGHT), 1.0, 1.0, HUMAN)]))
    return fg.SceneUpdate([fg.SceneEntityDeletion(t, 1, "")], entities)


def base_pose(pose: Pose2D, stamp_ns: int) -> fg.PoseInFrame:
    """The base pose on the map."""
    return fg.PoseInFrame(fg.Time.of(stamp_ns), MAP, fg.Pose.at(pose.x, pose.y, 0.0, pose.yaw))


def poses(points: list[Pose2D], stamp_ns: int) -> fg.PosesInFrame:
    """A path or trajectory on the map: its poses, each heading along the way."""
    return fg.PosesInFrame(fg.Time.of(stamp_ns), MAP, [fg.Pose.at(q.x, q.y, 0.0, q.yaw) for q in points])


def along(points: list[tuple[float, float]], end_yaw: float) -> list[Pose2D]:
    """Poses at the points of a polyline, each facing the next point (the last one `end_yaw`)."""
    out = []
    for (x, y), nxt in zip(points, [*points[1:], None]):
        yaw = math.degrees(math.atan2(nxt[1] - y, nxt[0] - x)) if nxt is not None and nxt != (x, y) else end_yaw
        out.append(Pose2D(x, y, yaw))
    return out
