"""Shipped environments (semantic maps) and scenarios: the one source of truth for geometry.

The KB loads these files into its RDF store; the grounding CLI and the simulator read them
directly. Object altitude is derived (support height plus half the object's height, docs/design.md §1).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import TypeVar

import msgspec

from shared.catalogue import checked_name
from shared.geometry import Box, Cylinder, Point2, Point3D, Pose2D, Wall

T = TypeVar("T")


class Furniture(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A furniture piece of a map: its ontology class and its oriented-box geometry."""

    name: str
    cls: str
    x: float
    y: float
    yaw: float
    l: float
    w: float
    h: float

    def box(self) -> Box:
        return Box(self.name, self.x, self.y, self.yaw, self.l, self.w, self.h)


class GraspableObject(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """An object standing on a furniture surface (`parent`); x, y its centre on the floor plan."""

    name: str
    cls: str
    parent: str
    x: float
    y: float
    l: float
    w: float
    h: float
    yaw: float = 0.0


class Place(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A named place: home, order (where the user is served), charging."""

    name: str
    x: float
    y: float
    yaw: float = 0.0


class Environment(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A semantic map: furniture, walls, round obstacles, places and the objects believed to be there."""

    name: str
    description: str
    furniture: list[Furniture]
    walls: list[Wall] = []
    cylinders: list[Cylinder] = []
    places: list[Place] = []
    objects: list[GraspableObject] = []

    def piece(self, name: str) -> Furniture:
        """The furniture piece called `name`; KeyError names the known pieces if absent."""
        for f in self.furniture:
            if f.name == name:
                return f
        raise KeyError(f"no furniture {name!r} in {self.name}; known: {', '.join(f.name for f in self.furniture)}")

    def obj(self, name: str) -> GraspableObject:
        """The object called `name`; KeyError names the known objects if absent."""
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(f"no object {name!r} in {self.name}; known: {', '.join(o.name for o in self.objects)}")

    def altitude(self, obj: GraspableObject) -> float:
        """Height of the object's centre: the support surface plus half the object (docs/design.md §1)."""
        return self.piece(obj.parent).h + obj.h / 2.0

    def location(self, name: str) -> Point3D:
        """The 3-D centre of object `name` as this map holds it."""
        o = self.obj(name)
        return Point3D(o.x, o.y, self.altitude(o))

    def place(self, name: str) -> Place:
        for p in self.places:
            if p.name == name:
                return p
        raise KeyError(f"no place {name!r} in {self.name}; known: {', '.join(p.name for p in self.places)}")


class Walker(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A person walking a route through the home during a task: waypoints, speed (m/s), how long they stand at
    each waypoint (seconds, one per waypoint, missing ones 0) and when they set off (sim seconds)."""

    name: str
    route: list[Point2]
    speed: float = 0.8
    pauses: list[float] = []
    start_s: float = 0.0
    r: float = 0.25


class Scenario(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A run: a map, where the robot starts, where objects truly are (the simulator's truth),
    what the KB is told (its estimate; defaults to the map's objects), the sensor errors and the people
    walking through the home."""

    name: str
    env: str
    robot: Pose2D
    truth: list[GraspableObject]
    belief: list[GraspableObject] = []
    e_nav: float = 0.02
    e_obj: float = 0.005
    seed: int = 0
    description: str = ""
    people: list[Walker] = []


def _names(folder: str) -> list[str]:
    root = resources.files("shared") / folder
    return sorted(p.name.removesuffix(".json") for p in root.iterdir() if p.name.endswith(".json"))


def _load(folder: str, kind: str, name: str, tp: type[T]) -> T:
    """The shipped file `name` of `folder`; UnknownName (a ValueError) unless `name` is in the catalogue."""
    path = resources.files("shared") / folder / f"{checked_name(kind, name, _names(folder))}.json"
    return msgspec.json.decode(path.read_bytes(), type=tp)


def environment_names() -> list[str]:
    """Names of the shipped maps."""
    return _names("environments")


def load_environment(name: str) -> Environment:
    """Load a shipped map by name (e.g. 'ipa-kitchen'); ValueError lists the known names."""
    return _load("environments", "environment", name, Environment)


def scenario_names() -> list[str]:
    """Names of the shipped scenarios."""
    return _names("scenarios")


def load_scenario(name: str) -> Scenario:
    """Load a shipped scenario by name (e.g. 'exp2'); ValueError lists the known names."""
    return _load("scenarios", "scenario", name, Scenario)


def read_scenario(path: Path) -> Scenario:
    """A scenario from a JSON file (as the shipped ones, or `srs bench fetch --save-scenarios` writes); ValueError
    with a one-line reason if the file cannot be read or is not a scenario."""
    try:
        return msgspec.json.decode(path.read_bytes(), type=Scenario)
    except (OSError, msgspec.DecodeError) as exc:
        raise ValueError(f"cannot read a scenario from {path}: {exc}") from exc
