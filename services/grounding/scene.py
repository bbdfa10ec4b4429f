"""Scenes for the offline CLI and the plots: a JSON scene file, or one built from the shipped map data."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import msgspec

from services.grounding.errors import BadScene
from shared.environment import GraspableObject, load_environment, load_scenario
from shared.geometry import Point3D, Pose2D
from shared.messages.grounding import GraspRequest


def read_scene(path: Path) -> GraspRequest:
    """A scene file: {"object", "robot", "furniture", "cylinders", "walls", "e_nav", "e_obj", "profile"}."""
    try:
        return msgspec.json.decode(path.read_bytes(), type=GraspRequest)
    except msgspec.DecodeError as exc:
        raise BadScene(f"{path}: {exc}") from exc


def environment_scene(
    env_name: str, object_name: str | None, robot: Pose2D, objects: Sequence[GraspableObject] = ()
) -> GraspRequest:
    """The scene of a shipped map (the same data the KB loads), with object `object_name` if given;
    `objects` overrides where the map puts objects."""
    env = load_environment(env_name)
    if objects:
        env = msgspec.structs.replace(env, objects=list(objects))
    try:
        obj: Point3D | None = None if object_name is None else env.location(object_name)
    except KeyError as exc:
        raise BadScene(str(exc.args[0])) from exc
    return GraspRequest(
        robot=robot,
        object=obj,
        furniture=[f.box() for f in env.furniture],
        cylinders=env.cylinders,
        walls=env.walls,
    )


def scenario_scene(name: str, object_name: str | None) -> GraspRequest:
    """The scene of a shipped scenario (thesis experiment): its map, the KB's belief, robot start and errors."""
    sc = load_scenario(name)
    req = environment_scene(sc.env, object_name, sc.robot, sc.belief or sc.truth)
    return msgspec.structs.replace(req, e_nav=sc.e_nav, e_obj=sc.e_obj)
