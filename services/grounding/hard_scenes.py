"""Grounding scenes of the hard world, stored as data (services/grounding/hard_scenes.json): every grounding our
method asked for in `srs bench fetch --world hard --trials 60 --seed 0` (clutter, the target's yaw, the grasp types
that failed, the people seen), then those after a failed grasp or without the top grasp's sweep in 20 trials drawn
with seed 0 (`python -m harness.record_scenes`), each with the answer the grounding gave when they were recorded, so
that a faster grounding can be checked to give the same answers and timed on the hard world's own load without the
simulator.

When the grounding is meant to answer differently (a change of the model, not of its speed), write the new answers
with `python -m services.grounding.hard_scenes` and say why in the commit."""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

import msgspec
import shapely

from services.grounding.clutter import FailedFrom
from services.grounding.grasp import GraspGrounding, ground_grasp
from services.grounding.obstacles import Obstacles
from services.grounding.people import person_capsules
from services.grounding.scene import environment_scene
from shared.errors import DomainError
from shared.geometry import Box, Point3D, Pose2D
from shared.messages.grounding import FailedGrasp, GraspRequest, Person
from shared.profile import load_profile

PROFILE = "sim"
"""The hard world's robot: the simulated one, whose profile keeps a ring per grasp type."""


class Answer(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """What the grounding answered: p*, c, c*, R*'s description and its polygon's measures, or the error's text."""

    error: str = ""
    layer: str = ""
    open_types: list[str] = []
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    c: float = 0.0
    c_star: float = 0.0
    band: tuple[float, float] = (0.0, 0.0)
    RL: float = 0.0
    alpha: float = 0.0
    branch: int = 0
    bounded_by: list[str] = []
    area: float = 0.0
    length: float = 0.0
    bounds: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    centroid: tuple[float, float] = (0.0, 0.0)


class HardScene(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """One grounding of the hard world: the map, where the robot believed it stood, the detected object, the error
    budget e, the clutter seen, the target's yaw, the grasp types excluded, the people seen and the time to arrive,
    the bearings grasps failed from and whether the top grasp's sweep counted (GraspRequest.failed and .sweep)."""

    trial: int
    env: str
    robot: Pose2D
    object: Point3D
    e: float
    clutter: list[Box] = []
    object_yaw: float | None = None
    exclude: list[str] = []
    people: list[Person] = []
    arrive_s: float = 0.0
    answer: Answer = Answer()
    failed: list[FailedGrasp] = []
    sweep: bool = True


@functools.cache
def load_hard_scenes() -> tuple[HardScene, ...]:
    """The stored scenes."""
    data = resources.files("services.grounding").joinpath("hard_scenes.json").read_bytes()
    return tuple(msgspec.json.decode(data, type=list[HardScene]))


@functools.lru_cache(maxsize=8)
def _map_scene(env: str) -> GraspRequest:
    """A map's furniture, cylinders and walls, read once as the fetch trials read each map once."""
    return environment_scene(env, None, Pose2D(0.0, 0.0, 0.0))


@functools.lru_cache(maxsize=8)
def _map_obstacles(env: str) -> Obstacles:
    """A map's obstacles, built once as the fetch trials do (people change, the furniture does not)."""
    req = _map_scene(env)
    return Obstacles(req.furniture, req.cylinders, req.walls)


def scene_obstacles(scene: HardScene) -> Obstacles:
    """The obstacles the fetch grounds the scene among: the map's, rebuilt with the people's grown footprints when it
    saw people."""
    if not scene.people:
        return _map_obstacles(scene.env)
    req = _map_scene(scene.env)
    return Obstacles(req.furniture, req.cylinders, req.walls, person_capsules(scene.people, scene.arrive_s))


def ground_scene(scene: HardScene) -> GraspGrounding:
    """Ground the scene as the hard world's fetch does: among its obstacles, with its clutter, yaw, excluded types,
    failed bearings and sweep."""
    return ground_grasp(scene.object, scene.robot, scene_obstacles(scene), load_profile(PROFILE), scene.e, scene.clutter,
                        scene.object_yaw, scene.exclude, [FailedFrom(f.grasp_type, f.bearing_deg) for f in scene.failed], scene.sweep)


def bare(scene: HardScene) -> HardScene:
    """The scene as the thesis grounds it: no clutter, yaw, excluded types, failed grasps or people, on the HDZ-g, with e held under
    its support margin as in the thesis world's fetch (eq. 5.9 needs e < s - p)."""
    e = load_profile(PROFILE).layer_at(scene.object.z).error_budget(scene.e, per_type=False)
    return HardScene(scene.trial, scene.env, scene.robot, scene.object, e)


def attempt(scene: HardScene) -> None:
    """Ground the scene, a grounding error being an answer too (the fetch times those as well)."""
    try:
        ground_scene(scene)
    except DomainError:
        pass


def answer(scene: HardScene) -> Answer:
    """The grounding's answer to the scene now, or the text of the error it raised."""
    try:
        g = ground_scene(scene)
    except DomainError as exc:
        return Answer(error=f"{type(exc).__name__}: {exc}")
    p, r = g.pose, g.region
    polygon = r.polygon
    centre = polygon.centroid if not polygon.is_empty else shapely.Point(0.0, 0.0)
    return Answer("", g.layer, g.open_types, (p.x, p.y, p.yaw), p.c, p.c_star, r.band, r.RL, r.alpha, r.branch, r.bounded_by,
                  polygon.area, polygon.length, tuple(polygon.bounds), (centre.x, centre.y))


def rewrite_answers(path: Path) -> None:
    """Store the present grounding's answers with the scenes of `path`."""
    scenes = msgspec.json.decode(path.read_bytes(), type=list[HardScene])
    fresh = [msgspec.structs.replace(s, answer=answer(s)) for s in scenes]
    path.write_bytes(msgspec.json.encode(fresh) + b"\n")


if __name__ == "__main__":
    rewrite_answers(Path(__file__).with_name("hard_scenes.json"))
