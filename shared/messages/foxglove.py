"""Foxglove's own message types, as msgspec Structs that encode to what its JSON Schemas (shared/foxglove/*.json,
copied from foxglove-sdk) require: every field present (so no omit_defaults here), names as Foxglove spells them. Only the types the scene
channels use. `SCHEMAS` maps each top-level type to its schema's title (the channel's schema name)."""

from __future__ import annotations

import json
import math
from functools import cache
from importlib import resources
from typing import Any

import msgspec

from shared.recording.schema_rules import DRAFT_2020_12

LINE_STRIP, LINE_LOOP, LINE_LIST = 0, 1, 2
DEBUG, INFO, WARNING, ERROR = 1, 2, 3, 4


class Time(msgspec.Struct, frozen=True):
    """A timestamp: seconds and nanoseconds."""

    sec: int
    nsec: int

    @staticmethod
    def of(ns: int) -> Time:
        return Time(ns // 1_000_000_000, ns % 1_000_000_000)


FOREVER = Time(0, 0)
"""A lifetime of zero: the entity stays until replaced or deleted."""


class Vector3(msgspec.Struct, frozen=True):
    x: float
    y: float
    z: float


class Quaternion(msgspec.Struct, frozen=True):
    x: float
    y: float
    z: float
    w: float

    @staticmethod
    def yaw(deg: float) -> Quaternion:
        """A rotation about z by `deg` degrees."""
        h = math.radians(deg) / 2
        return Quaternion(0.0, 0.0, math.sin(h), math.cos(h))


IDENTITY = Quaternion(0.0, 0.0, 0.0, 1.0)


class Pose(msgspec.Struct, frozen=True):
    position: Vector3
    orientation: Quaternion

    @staticmethod
    def at(x: float, y: float, z: float = 0.0, yaw_deg: float = 0.0) -> Pose:
        return Pose(Vector3(x, y, z), Quaternion.yaw(yaw_deg))


class Color(msgspec.Struct, frozen=True):
    r: float
    g: float
    b: float
    a: float


class Point3(msgspec.Struct, frozen=True):
    x: float
    y: float
    z: float


class KeyValuePair(msgspec.Struct, frozen=True):
    key: str
    value: str


class ArrowPrimitive(msgspec.Struct, frozen=True):
    pose: Pose
    shaft_length: float
    shaft_diameter: float
    head_length: float
    head_diameter: float
    color: Color


class CubePrimitive(msgspec.Struct, frozen=True):
    pose: Pose
    size: Vector3
    color: Color


class SpherePrimitive(msgspec.Struct, frozen=True):
    pose: Pose
    size: Vector3
    color: Color


class CylinderPrimitive(msgspec.Struct, frozen=True):
    pose: Pose
    size: Vector3
    bottom_scale: float
    top_scale: float
    color: Color


class LinePrimitive(msgspec.Struct, frozen=True):
    type: int
    pose: Pose
    thickness: float
    scale_invariant: bool
    points: list[Point3]
    color: Color
    colors: list[Color]
    indices: list[int]


class TriangleListPrimitive(msgspec.Struct, frozen=True):
    pose: Pose
    points: list[Point3]
    color: Color
    colors: list[Color]
    indices: list[int]


class TextPrimitive(msgspec.Struct, frozen=True):
    pose: Pose
    billboard: bool
    font_size: float
    scale_invariant: bool
    color: Color
    text: str


class ModelPrimitive(msgspec.Struct, frozen=True):
    pose: Pose
    scale: Vector3
    color: Color
    override_color: bool
    url: str
    media_type: str
    data: str


class SceneEntity(msgspec.Struct, frozen=True, kw_only=True):
    """A named thing in a frame, made of primitives; built with only the lists it uses."""

    timestamp: Time
    frame_id: str
    id: str
    lifetime: Time = FOREVER
    frame_locked: bool = False
    metadata: list[KeyValuePair] = []
    arrows: list[ArrowPrimitive] = []
    cubes: list[CubePrimitive] = []
    spheres: list[SpherePrimitive] = []
    cylinders: list[CylinderPrimitive] = []
    lines: list[LinePrimitive] = []
    triangles: list[TriangleListPrimitive] = []
    texts: list[TextPrimitive] = []
    models: list[ModelPrimitive] = []


class SceneEntityDeletion(msgspec.Struct, frozen=True):
    """type 0: the entity `id`; type 1: every entity (of this channel)."""

    timestamp: Time
    type: int
    id: str


class SceneUpdate(msgspec.Struct, frozen=True):
    deletions: list[SceneEntityDeletion]
    entities: list[SceneEntity]


class FrameTransform(msgspec.Struct, frozen=True):
    timestamp: Time
    parent_frame_id: str
    child_frame_id: str
    translation: Vector3
    rotation: Quaternion


class FrameTransforms(msgspec.Struct, frozen=True):
    transforms: list[FrameTransform]


class PoseInFrame(msgspec.Struct, frozen=True):
    timestamp: Time
    frame_id: str
    pose: Pose


class PosesInFrame(msgspec.Struct, frozen=True):
    timestamp: Time
    frame_id: str
    poses: list[Pose]


class Log(msgspec.Struct, frozen=True):
    timestamp: Time
    level: int
    message: str
    name: str
    file: str
    line: int


SCHEMAS: dict[type, str] = {SceneUpdate: "SceneUpdate", FrameTransforms: "FrameTransforms", PoseInFrame: "PoseInFrame",
                            PosesInFrame: "PosesInFrame", Log: "Log"}


@cache
def _schema(name: str) -> dict[str, Any]:
    return json.loads((resources.files("shared") / "foxglove" / f"{name}.json").read_text())


def foxglove_type_schema(tp: type) -> tuple[str, dict[str, Any]] | None:
    """(title, JSON Schema with `$schema` declared) of one of Foxglove's types; None for any other type."""
    name = SCHEMAS.get(tp)
    if name is None:
        return None
    body = _schema(name)
    return body["title"], {"$schema": DRAFT_2020_12, **body}
