"""The hard world of `srs bench fetch --world hard` (issue 15): the thesis world's placements plus clutter,
larger sensor errors and people walking about, and the trials as data so that any run can be repeated exactly.

Around each target stand 2 to 6 boxes and bottles within CLUTTER_RADIUS of it on the same surface (not touching
it nor each other, EDGE_INSET inside the surface's edges); localisation noise is up to 0.05 m and detection
noise up to 0.03 m. A placement is kept only if the simulator's own grasp motion works from some base pose with
that clutter (harness.fetch_trials.graspable) and a scan pose sees the target: every trial can be done.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import msgspec
import numpy as np
import shapely

from harness.fetch_trials import (
    EDGE_INSET,
    ENVIRONMENTS,
    Outcome,
    Trial,
    altitude,
    graspable,
    home,
    place,
    scene,
    seen_from_a_scan_pose,
)
from services.sim.crowd import CLEARANCE
from services.sim.errors import SimFailure
from services.sim.navigation import Disc
from services.sim.simulation import Simulation
from shared.environment import Furniture, GraspableObject, Scenario, Walker
from shared.geometry import Point2, Point3D
from shared.messages import sim as m

CLUTTER_RADIUS = 0.25
CLUTTER_COUNT = (2, 6)
CLUTTER_GAP = 0.02
"""Footprints of clutter stand at least this far from the target and from each other."""
CLUTTER_KINDS = (("Box", 0.07, 0.07, 0.2), ("Box", 0.10, 0.05, 0.12), ("Bottle", 0.07, 0.07, 0.22))
"""Class and size (l, w, h): a carton like the milk, a medicine-box-sized one, a bottle (thesis 6.2's objects)."""
E_NAV_MAX = 0.05
E_OBJ_MAX = 0.03
PLACEMENT_TRIES = 200
WALKERS = (1, 2)
WALK_SPEED = (0.3, 1.2)
PAUSE_MAX_S = 15.0
START_MAX_S = 40.0
NEAR = (0.55, 1.0)
"""A walker's route passes this far from the target (where a base would stand) and stands there a while."""
WANDER = (2.5, 4.0)
"""Routes start and end this far from the target: beyond the scan poses and the grasp region, where a person who
stays (before setting off, after arriving) does not stand for good where the robot must work."""
PERSON_RADIUS = 0.25
AWAY_FROM_HOME = 1.5
"""Routes start and end this far from the robot's start, so that nobody walks into a robot that has not moved."""


def footprint(o: GraspableObject) -> shapely.Polygon:
    """An object's floor footprint."""
    c, s = math.cos(math.radians(o.yaw)), math.sin(math.radians(o.yaw))
    return shapely.Polygon([(o.x + c * u - s * v, o.y + s * u + c * v) for u, v in ((-o.l / 2, -o.w / 2), (o.l / 2, -o.w / 2), (o.l / 2, o.w / 2), (-o.l / 2, o.w / 2))])


def clutter_around(target: GraspableObject, f: Furniture, rng: np.random.Generator) -> tuple[GraspableObject, ...]:
    """2 to 6 objects on piece f within CLUTTER_RADIUS of the target, apart from it and each other, inside the
    surface: as many as fit in PLACEMENT_TRIES draws."""
    want = int(rng.integers(CLUTTER_COUNT[0], CLUTTER_COUNT[1] + 1))
    surface = shapely.Polygon(f.box().corners()).buffer(-EDGE_INSET)
    taken = [footprint(target)]
    out: list[GraspableObject] = []
    for _ in range(PLACEMENT_TRIES):
        if len(out) == want:
            break
        cls, length, width, height = CLUTTER_KINDS[int(rng.integers(len(CLUTTER_KINDS)))]
        r, a = rng.uniform(0.06, CLUTTER_RADIUS), rng.uniform(0.0, 2 * math.pi)
        o = GraspableObject(f"{cls}{len(out) + 1}", cls, f.name, target.x + r * math.cos(a), target.y + r * math.sin(a),
                            length, width, height, float(rng.uniform(0.0, 180.0)))
        foot = footprint(o)
        if surface.covers(foot) and all(foot.distance(t) >= CLUTTER_GAP for t in taken):
            taken.append(foot)
            out.append(o)
    return tuple(out)


def _free_point(sim: Simulation, cx: float, cy: float, lo: float, hi: float, rng: np.random.Generator) -> tuple[float, float] | None:
    """A point lo to hi metres from (cx, cy) where a person fits (the base's clearance), AWAY_FROM_HOME from where
    the robot starts, or None after some tries."""
    assert sim.nav is not None and sim.scenario is not None
    start = sim.scenario.robot
    for _ in range(PLACEMENT_TRIES):
        r, a = rng.uniform(lo, hi), rng.uniform(0.0, 2 * math.pi)
        x, y = cx + r * math.cos(a), cy + r * math.sin(a)
        if sim.nav.blocker(x, y) is None and math.hypot(x - start.x, y - start.y) >= AWAY_FROM_HOME:
            return float(x), float(y)
    return None


def leaves_a_way(sim: Simulation, stay: tuple[float, float], near: tuple[float, float]) -> bool:
    """Whether a person standing for good at `stay` leaves the robot a way from its start to `near` (beside the
    target) that keeps its clearance from them: nobody stays in a doorway the robot must pass."""
    assert sim.nav is not None and sim.scenario is not None
    start = sim.scenario.robot
    try:
        sim.nav.avoiding([Disc("stays", *stay, PERSON_RADIUS, CLEARANCE)]).to_pose((start.x, start.y), near)
    except SimFailure:
        return False
    return True


def walkers_around(sim: Simulation, target: GraspableObject, rng: np.random.Generator) -> tuple[Walker, ...]:
    """1 or 2 people walking through the home during the task: from somewhere WANDER from the target to a spot
    beside it (where a base would stand), standing there up to PAUSE_MAX_S, then on to somewhere WANDER away, where
    they stand before and after leaving the robot a way to the target (leaves_a_way); routes
    along collision-free paths, speeds 0.3 to 1.2 m/s, setting off within START_MAX_S."""
    assert sim.nav is not None
    out = []
    for k in range(int(rng.integers(WALKERS[0], WALKERS[1] + 1))):
        a, b, c = (_free_point(sim, target.x, target.y, *WANDER, rng), _free_point(sim, target.x, target.y, *NEAR, rng),
                   _free_point(sim, target.x, target.y, *WANDER, rng))
        if a is None or b is None or c is None:
            continue
        try:
            there, on = sim.nav.to_pose(a, b).points, sim.nav.to_pose(b, c).points
        except SimFailure:
            continue
        if not all(leaves_a_way(sim, stay, b) for stay in (a, c)):
            continue
        route = [*there, *on[1:]]
        pauses = [0.0] * (len(there) - 1) + [float(rng.uniform(0.0, PAUSE_MAX_S))]
        out.append(Walker(f"Person{k + 1}", Point2.of(route), float(rng.uniform(*WALK_SPEED)), pauses, float(rng.uniform(0.0, START_MAX_S)), PERSON_RADIUS))
    return tuple(out)


def harden(sim: Simulation, trial: Trial, rng: np.random.Generator, people: bool = False) -> Trial | None:
    """The trial with clutter and sensor errors drawn, or None if the target can then not be grasped from any
    base pose or not be seen from any scan pose."""
    env = scene(trial.env).env
    f = env.piece(trial.obj.parent)
    hard = Trial(trial.index, trial.env, trial.obj, trial.estimate, trial.seed, clutter_around(trial.obj, f, rng),
                 float(rng.uniform(0.01, E_NAV_MAX)), float(rng.uniform(0.005, E_OBJ_MAX)))
    sim.reset(m.ResetRequest(inline=Scenario("placing", trial.env, home(env), [trial.obj, *hard.clutter])))
    assert sim.world is not None
    point = Point3D(trial.obj.x, trial.obj.y, altitude(f))
    if graspable(sim, point) and seen_from_a_scan_pose(sim, hard, point, sim.world.objects[trial.obj.name]):
        return replace(hard, people=walkers_around(sim, trial.obj, rng)) if people else hard
    return None


def make_hard_trials(n: int, seed: int, tick: Callable[[], None] = lambda: None, people: bool = False) -> list[Trial]:
    """n hard trials spread round-robin over the three maps, reproducible from `seed`, with people walking about
    if `people`; tick() after each."""
    rng = np.random.default_rng(seed)
    sim = Simulation()
    try:
        out = []
        for k in range(n):
            while True:
                hard = harden(sim, place(sim, k, ENVIRONMENTS[k % len(ENVIRONMENTS)], rng), rng, people)
                if hard is not None:
                    out.append(hard)
                    break
            tick()
        return out
    finally:
        sim.close()


def save_trials(trials: list[Trial], path: Path) -> None:
    """Write trials as JSON: the data a run can be repeated from exactly."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(msgspec.json.format(msgspec.json.encode(trials), indent=1) + b"\n")


def save_scenarios(trials: list[Trial], folder: Path) -> list[Path]:
    """Write each trial as a scenario file fetch-N.json in `folder`, for the live system (`srs fetch --scenario-file`)."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for trial in trials:
        scenario = trial.scenario()
        path = folder / f"{scenario.name}.json"
        path.write_bytes(msgspec.json.format(msgspec.json.encode(scenario), indent=1) + b"\n")
        out.append(path)
    return out


def load_trials(path: Path) -> list[Trial]:
    """Trials written by save_trials; ValueError with a one-line reason if the file is not that."""
    try:
        return msgspec.json.decode(path.read_bytes(), type=list[Trial])
    except (OSError, msgspec.DecodeError) as exc:
        raise ValueError(f"cannot read trials from {path}: {exc}") from exc


def append_outcome(outcome: Outcome, path: Path) -> None:
    """Add one outcome to a JSON-lines file as soon as it is known: a run killed loses none it finished."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("ab") as f:
        f.write(msgspec.json.encode(outcome) + b"\n")


def load_outcomes(path: Path) -> list[Outcome]:
    """The outcomes append_outcome wrote (none if the file is not there yet; a last line cut short by a kill is left
    out); ValueError with a one-line reason if the file is not that."""
    if not path.exists():
        return []
    lines = path.read_bytes().splitlines()
    try:
        out = [msgspec.json.decode(line, type=Outcome) for line in lines[:-1] if line.strip()]
    except (OSError, msgspec.DecodeError) as exc:
        raise ValueError(f"cannot read outcomes from {path}: {exc}") from exc
    try:
        return out + ([msgspec.json.decode(lines[-1], type=Outcome)] if lines and lines[-1].strip() else [])
    except msgspec.DecodeError:
        return out
