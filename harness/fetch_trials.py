"""Randomised fetch trials in the simulator, where grounding methods meet reality (`srs bench fetch`, issue 8).

A trial is a milk box placed anywhere reachable on a furniture surface of a shipped map and the KB's estimate
of it (off by up to 0.15 m). Every method runs every trial from the same seed, so up to its own grounding it
sees the same world, noise and detection: the robot scans the supporting piece from the scan pose nearest the
estimate (the scan grounding), detects the object, grounds a base goal from the detection, drives there with
localisation noise, re-checks the reach (ours, thesis eq. 4.4, re-grounding below the threshold) and grasps.
"""

from __future__ import annotations

import functools
import math
import multiprocessing
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass

import numpy as np
import shapely
from msgspec.structs import replace as replace_struct
from rich.table import Table

from services.grounding.baselines import naive_pose, sampled_pose, srs_pose
from services.grounding.clutter import FailedFrom
from services.grounding.frs import working_heading
from services.grounding.grasp import ground_grasp, reach_check
from services.grounding.hard_scenes import HardScene
from services.grounding.obstacles import Obstacles
from services.grounding.people import person_capsules
from services.grounding.scan import scan_plan
from services.sim.detection import visible
from services.sim.errors import SimFailure
from services.sim.grasp_motion import Failed, GraspMotion
from services.sim.grasping import GraspSolver, GraspType
from services.sim.robot import ARM_PARK
from services.sim.simulation import Simulation, disc
from services.sim.timing import TimeModel
from shared.bench import percentiles
from shared.environment import (
    Environment,
    Furniture,
    GraspableObject,
    Scenario,
    Walker,
    load_environment,
)
from shared.errors import DomainError
from shared.geometry import Box, Point2, Point3D, Pose2D, mean_point
from shared.messages import sim as m
from shared.messages.coordinator import StartRequest
from shared.messages.grounding import GRASP_TYPES, FailedGrasp, Person
from shared.profile import RobotProfile, load_profile
from shared.region_goal import region_goal

ENVIRONMENTS = ("ipa-kitchen", "milan-home", "salford-house")
METHODS = ("ours", "ours-pose", "srs", "naive", "sampling")
"""ours drives into the grounded region, ours-pose to its exact pose p*; the baselines only give poses."""
MILK = (0.07, 0.07, 0.2)
ESTIMATE_OFF = 0.15
EDGE_INSET = 0.05
GRIP_ROOM = 0.12
ORACLE_STEP_DEG = 5.0
BASELINES = ("srs", "naive", "sampling")
TARGETS = {"ours_success": 0.98, "grounding_speedup_vs_sampling": 100.0, "region_vs_pose_saving": 0.30}
HARD_TARGETS = {"ours_success": 0.95, "grounding_speedup_vs_sampling": 100.0, "grounding_p50_ms": 5.0}
MAX_PEOPLE_REGROUNDINGS = 2
"""How often a person in the way may send the robot to ground again before the fetch fails."""
DEFAULTS_TIME = TimeModel()
DEFAULTS = StartRequest(obj="")
"""The coordinator's defaults: e_nav, e_obj and how many re-groundings it allows."""


@dataclass(frozen=True)
class Trial:
    """One randomised fetch: the map, the object's true placement, the KB's estimate and the noise seed; in the
    hard world (hard_world.py) also the clutter around the object and larger sensor errors."""

    index: int
    env: str
    obj: GraspableObject
    estimate: tuple[float, float]
    seed: int
    clutter: tuple[GraspableObject, ...] = ()
    e_nav: float = DEFAULTS.e_nav
    e_obj: float = DEFAULTS.e_obj
    people: tuple[Walker, ...] = ()

    def scenario(self) -> Scenario:
        """The trial as a scenario: the object's and the clutter's truth, the KB's estimate of the object as its
        belief, the robot at home, the sensor errors and the people walking about (`srs fetch --scenario-file`
        runs it on the live system)."""
        believed = replace_struct(self.obj, x=self.estimate[0], y=self.estimate[1])
        return Scenario(f"fetch-{self.index}", self.env, home(scene(self.env).env), [self.obj, *self.clutter], [believed],
                        e_nav=self.e_nav, e_obj=self.e_obj, seed=self.seed, people=list(self.people))


@dataclass(frozen=True)
class Outcome:
    """One method on one trial: whether the grasp worked (else why not), re-groundings, the wall time of each
    grounding, the sim time spent driving from the scan pose to the grasp (None if it never got there), how
    often a region could not be entered and the exact pose was used instead, and the detection it grounded from."""

    trial: int
    env: str
    method: str
    success: bool
    reason: str
    phase: str = ""
    """Where a failure happened: scan, ground, drive, or grasp: <the phase of the grasp motion>."""
    regroundings: int = 0
    ground_s: tuple[float, ...] = ()
    reach_s: float | None = None
    pose_fallbacks: int = 0
    detected: tuple[float, float] | None = None
    final: Pose2D | None = None
    """Where the base truly stood at the end."""
    goal: Pose2D | None = None
    region: tuple[tuple[float, float], ...] = ()
    """The last goal the method grounded: its pose and (ours) the region's outline."""
    people_regroundings: int = 0
    """How often a person in the way made the method ground again (or, for the baselines, drive again)."""
    closest_person: float | None = None
    """The smallest gap (m, edge to edge) between the base and a person over the run, if people walked about."""
    closer_moves: int = 0
    """Steps where the base's own move took it within 0.5 m of a person, nearer than standing (none, if navigation
    keeps its clearance; a person may still walk up to a robot that stands)."""


@dataclass(frozen=True)
class Goal:
    """Where a method sends the base: an exact pose, and for ours also the region to enter, the error budget it
    grounded with and the grasp types it left open."""

    pose: Pose2D
    region: m.RegionGoal | None = None
    e: float = DEFAULTS.e_nav + DEFAULTS.e_obj
    open_types: tuple[str, ...] = GRASP_TYPES


@dataclass(frozen=True)
class Scene:
    """A map's data as the grounding sees it: its obstacles for the fuzzy constraints and base checks."""

    env: Environment
    obstacles: Obstacles


@functools.lru_cache(maxsize=len(ENVIRONMENTS))
def scene(env_name: str) -> Scene:
    """The (cached) grounding scene of a shipped map."""
    env = load_environment(env_name)
    return Scene(env, Obstacles([f.box() for f in env.furniture], env.cylinders, env.walls))


def home(env: Environment) -> Pose2D:
    """Where the robot starts a fetch: the map's home place."""
    place = env.place("home")
    return Pose2D(place.x, place.y, place.yaw)


def sim_profile() -> RobotProfile:
    """The simulated robot's own profile (built by its Ch. 3 procedure): what every method grounds with."""
    return load_profile("sim")


def altitude(f: Furniture) -> float:
    """The milk box's altitude standing on piece f."""
    return f.h + MILK[2] / 2


def gripper_room(env: Environment, f: Furniture, x: float, y: float) -> bool:
    """Whether no other piece nor a wall comes within GRIP_ROOM of an object at (x, y) on f."""
    foot = shapely.Point(x, y).buffer(GRIP_ROOM)
    others = [shapely.Polygon(g.box().corners()) for g in env.furniture if g.name != f.name]
    return not any(foot.intersects(o) for o in others + [shapely.LineString([w.a, w.b]) for w in env.walls])


def scan_poses(trial: Trial, start: Pose2D) -> list[Pose2D]:
    """The scan grounding's poses for the supporting piece, the one nearest the KB's estimate first."""
    sc = scene(trial.env)
    parent = sc.env.piece(trial.obj.parent).box()
    poses = scan_plan(parent, start, sc.obstacles, sc.env.walls, sim_profile()).poses
    return sorted(poses, key=lambda p: math.hypot(p.x - trial.estimate[0], p.y - trial.estimate[1]))


def grasp_score(sim: Simulation, obj: Point3D) -> Callable[[Sequence[Pose2D]], np.ndarray]:
    """The simulator's quick test of many base poses at once for grasping the milk box located at `obj` (the sampling
    placer's score): 0 where the base collides, else how many of the four grasp types its IK and final-configuration
    collision check find (thesis Ch. 3's test). The base test runs on all poses in one vectorised call, and the IK
    only where the wrist can reach (GraspSolver.may_reach): the scores, and the arm's configuration it leaves (where
    GraspMotion.plan starts from), are those of checking pose by pose."""
    assert sim.world is not None and sim.nav is not None
    world, nav = sim.world, sim.nav
    solver = GraspSolver(world.robot, world.names)
    body = world.objects["MilkBox0"]
    at = (obj.x, obj.y, obj.z)

    def score(poses: Sequence[Pose2D]) -> np.ndarray:
        """Grasp types whose final configuration works from each pose."""
        bases = np.array([(q.x, q.y, q.yaw) for q in poses], dtype=float).reshape(-1, 3)
        free = nav.free(bases[:, 0], bases[:, 1])
        tried = solver.may_reach(bases, at, GRASP_TYPES) & free[:, None]
        out = np.zeros(len(poses), dtype=int)
        for i in np.flatnonzero(tried.any(axis=1)).tolist():
            world.robot.set_base(poses[i])
            out[i] = sum(solver.check(t, at, body).ok for t, tries in zip(GRASP_TYPES, tried[i], strict=True) if tries)
        last = np.flatnonzero(free)[-1:].tolist()
        if last and not tried[last[0], -1]:  # the placer's verify plans from the arm where the last check left it
            world.robot.set_base(poses[last[0]])
            solver.check(GRASP_TYPES[-1], at, body)
        return out

    return score


def motion_check(sim: Simulation, obj: Point3D) -> Callable[[Pose2D], bool]:
    """The simulator's whole physical test of a base pose for grasping the milk box located at `obj`: the base
    stands free and some grasp type's whole motion plans collision-free (grasp_motion.py, without its physics)."""
    assert sim.world is not None and sim.nav is not None
    world, nav = sim.world, sim.nav
    motion = GraspMotion(world.robot, world.names, world.objects["MilkBox0"], MILK[2])

    def plans(grasp_type: GraspType) -> bool:
        try:
            motion.plan(grasp_type, (obj.x, obj.y, obj.z))
        except Failed:
            return False
        return True

    def check(pose: Pose2D) -> bool:
        """Whether some grasp type's motion works from `pose`."""
        if nav.blocker(pose.x, pose.y) is not None:
            return False
        world.robot.set_base(pose)
        return any(plans(t) for t in GRASP_TYPES)

    return check


def graspable(sim: Simulation, obj: Point3D) -> bool:
    """Whether the simulator grasps the object with some grasp type from some collision-free base pose on the
    robot's ring at that altitude (inner plateau edge, centre, outer plateau edge, every ORACLE_STEP_DEG): the
    physical test of a reachable placement, independent of every method."""
    profile = sim_profile()
    layer = profile.layer_at(obj.z)
    works = motion_check(sim, obj)
    for radius in (layer.r_in, layer.r_c, layer.r_out):
        for k in range(round(360.0 / ORACLE_STEP_DEG)):
            a = math.radians(k * ORACLE_STEP_DEG)
            x, y = obj.x + radius * math.cos(a), obj.y + radius * math.sin(a)
            if works(Pose2D(x, y, working_heading(x, y, obj.x, obj.y, profile))):
                return True
    return False


def seen_from_a_scan_pose(sim: Simulation, trial: Trial, obj: Point3D, body: int) -> bool:
    """Whether the object is in view from at least one of its scan poses."""
    assert sim.world is not None and sim.scenario is not None
    for pose in scan_poses(trial, sim.scenario.robot):
        sim.world.robot.set_base(pose)
        if visible(sim.world.robot, (obj.x, obj.y, obj.z), body):
            return True
    return False


def place(sim: Simulation, index: int, env_name: str, rng: np.random.Generator) -> Trial:
    """A random reachable placement on a random piece whose surface lies in a reachable layer: uniform on
    the surface (EDGE_INSET inside the edges), with room for the gripper, graspable in the simulator and in
    view from a scan pose; the KB's estimate is off by up to ESTIMATE_OFF."""
    env = scene(env_name).env
    profile = sim_profile()
    pieces = [f for f in env.furniture if any(layer.reachable and layer.contains(altitude(f)) for layer in profile.layers)]
    sim.reset(m.ResetRequest(inline=Scenario("placing", env_name, home(env), [])))
    assert sim.world is not None
    while True:
        f = pieces[int(rng.integers(len(pieces)))]
        u = rng.uniform(-(f.l / 2 - EDGE_INSET), f.l / 2 - EDGE_INSET)
        v = rng.uniform(-(f.w / 2 - EDGE_INSET), f.w / 2 - EDGE_INSET)
        c, s = math.cos(math.radians(f.yaw)), math.sin(math.radians(f.yaw))
        x, y = f.x + c * u - s * v, f.y + s * u + c * v
        if not gripper_room(env, f, x, y):
            continue
        obj = GraspableObject("MilkBox0", "MilkBox", f.name, x, y, *MILK)
        dx, dy = disc(rng, ESTIMATE_OFF)
        trial = Trial(index, env_name, obj, (x + dx, y + dy), int(rng.integers(2**31)))
        body = sim.world.add_object(obj, altitude(f))
        point = Point3D(x, y, altitude(f))
        try:
            if graspable(sim, point) and seen_from_a_scan_pose(sim, trial, point, body):
                return trial
        finally:
            sim.world.remove_object(obj.name)


def make_trials(n: int, seed: int, tick: Callable[[], None] = lambda: None) -> list[Trial]:
    """n trials spread round-robin over the three maps, reproducible from `seed`; tick() after each."""
    rng = np.random.default_rng(seed)
    sim = Simulation()
    try:
        out = []
        for k in range(n):
            out.append(place(sim, k, ENVIRONMENTS[k % len(ENVIRONMENTS)], rng))
            tick()
        return out
    finally:
        sim.close()


def clutter_boxes(trial: Trial, seen: Iterable[m.Detection]) -> list[Box]:
    """The clutter the robot saw, as the grounding takes it: the detected centre, the class's size and yaw
    (what the KB knows of an object class), the top height over the supporting surface."""
    by_name = {c.name: c for c in trial.clutter}
    top = scene(trial.env).env.piece(trial.obj.parent).h
    return [Box(d.name, d.x, d.y, by_name[d.name].yaw, by_name[d.name].l, by_name[d.name].w, top + by_name[d.name].h)
            for d in seen if d.name in by_name]


def remember(known: dict[str, m.Detection], seen: Iterable[m.Detection]) -> dict[str, m.Detection]:
    """What the robot knows of the other objects after a detection: everything seen before, each at its latest
    sighting. One view sees only part of the clutter (the rest stands behind the target or another object), and
    what it does not see has not gone."""
    return {**known, **{d.name: d for d in seen}}


def error_budget(trial: Trial, seen: Point3D, per_type: bool) -> float:
    """e = e_nav + e_obj of the trial's sensors, held under the layer's error budget (shared.profile.Layer.error_budget)."""
    return sim_profile().layer_at(seen.z).error_budget(trial.e_nav + trial.e_obj, per_type)


def people_seen(sim: Simulation) -> list[Person]:
    """The people the human sensing sees now, as the grounding takes them."""
    if sim.scenario is None or not sim.scenario.people:
        return []
    return [Person(p.x, p.y, p.vx, p.vy, p.r, p.name) for p in sim.sense_human().people]


def ground(method: str, sim: Simulation, trial: Trial, seen: Point3D, robot: Pose2D, samples: int, clutter: list[Box] | None = None,
           people: list[Person] | None = None, exclude: tuple[str, ...] = (), failed: tuple[FailedFrom, ...] = (), sweep: bool = True,
           heard: Callable[[HardScene], None] = lambda s: None) -> Goal:
    """Where `method` sends the base to grasp the object detected at `seen`, the robot believing it is at `robot`;
    ours also knows, in the hard world, the `clutter` it saw around the object and the target's footprint yaw (as
    the KB knows an object's class and pose), so it grounds per grasp type, the grasp types whose goal the base
    could not reach (`exclude`), the bearings grasps of a type `failed` from, and the `people` walking about, each
    an obstacle grown along their velocity until the robot gets there (services/grounding/people.py); the
    baselines do not look. Each grounding of ours is passed to heard() as a stored scene would hold it."""
    sc, profile = scene(trial.env), sim_profile()
    if method in ("ours", "ours-pose"):
        boxes = clutter or []
        per_type = bool(trial.clutter)
        e = error_budget(trial, seen, per_type)
        obstacles, arrive_s, yaw = sc.obstacles, 0.0, trial.obj.yaw if per_type else None
        if people:
            arrive_s = DEFAULTS_TIME.startup_s + math.hypot(seen.x - robot.x, seen.y - robot.y) / DEFAULTS_TIME.speed
            env = sc.env
            obstacles = Obstacles([f.box() for f in env.furniture], env.cylinders, env.walls, person_capsules(people, arrive_s))
        heard(HardScene(trial.index, trial.env, robot, seen, e, boxes, yaw, list(exclude), people or [], arrive_s,
                        failed=[FailedGrasp(f.grasp_type, f.bearing_deg) for f in failed], sweep=sweep))  # type: ignore[arg-type]
        g = ground_grasp(seen, robot, obstacles, profile, e, boxes, yaw, exclude, failed, sweep)
        pose = Pose2D(g.pose.x, g.pose.y, g.pose.yaw)
        region = region_goal(g.region.polygon, pose, (seen.x, seen.y), profile.working_direction_deg) if method == "ours" else None
        return Goal(pose, region, e, tuple(g.open_types))
    if method == "srs":
        return Goal(srs_pose(seen, robot, sc.obstacles, sc.env.walls, profile))
    if method == "naive":
        return Goal(naive_pose(seen, sc.env.piece(trial.obj.parent).box(), profile))
    if method == "sampling":
        assert sim.world is not None
        here = sim.world.robot.base_pose()
        try:
            return Goal(sampled_pose(seen, robot, grasp_score(sim, seen), np.random.default_rng(trial.seed), samples, profile, motion_check(sim, seen)))
        finally:
            sim.world.robot.set_base(here)
            sim.world.robot.set_arm(ARM_PARK)
    raise ValueError(f"unknown method {method!r}; known: {', '.join(METHODS)}")


def drive(sim: Simulation, goal: Goal) -> tuple[float, bool, str]:
    """Drive to the goal: into its region if it has one, else (or when the region cannot be entered, as the
    coordinator does) to its exact pose. Returns the sim seconds it took, whether it fell back to the pose and
    who blocked the way past the simulator's patience ("" if it arrived)."""
    fell_back = False
    if goal.region is not None:
        try:
            reply = sim.navigate(m.NavigateRequest(region=goal.region))
        except SimFailure:
            reply, fell_back = sim.navigate(m.NavigateRequest(pose=goal.pose)), True
    else:
        reply = sim.navigate(m.NavigateRequest(pose=goal.pose))
    return reply.duration_s, fell_back, reply.blocked_by if reply.outcome == "blocked" else ""


def scan(sim: Simulation, trial: Trial) -> tuple[Point3D, list[m.Detection]] | None:
    """Drive to the scan poses in turn until the object is detected; its measured location and everything else
    seen from there, or None."""
    assert sim.scenario is not None
    for pose in scan_poses(trial, sim.scenario.robot):
        try:
            for _ in range(1 + DEFAULTS.scan_retries):  # a person in the way: drive to the same scan pose again, as the coordinator does
                if sim.navigate(m.NavigateRequest(pose=pose)).outcome != "blocked":
                    break
            d = sim.detect(m.DetectRequest(trial.obj.name)).detections
        except SimFailure:
            continue
        seen = next(x for x in d if x.name == trial.obj.name)
        return Point3D(seen.x, seen.y, seen.z), [x for x in d if x.name != trial.obj.name]
    return None


def redetect(sim: Simulation, trial: Trial) -> tuple[Point3D, list[m.Detection]] | None:
    """The object and everything else seen from where the robot stands (its sensor looks over the back, where the
    arm works), or None if the object is not in view from there."""
    try:
        d = sim.detect(m.DetectRequest(trial.obj.name)).detections
    except SimFailure:
        return None
    seen = next(x for x in d if x.name == trial.obj.name)
    return Point3D(seen.x, seen.y, seen.z), [x for x in d if x.name != trial.obj.name]


def bearing(pose: Pose2D, obj: Point3D) -> float:
    """The bearing (deg) of a base pose seen from the object."""
    return math.degrees(math.atan2(pose.y - obj.y, pose.x - obj.x))


def run_trial(sim: Simulation, trial: Trial, method: str, samples: int, heard: Callable[[HardScene], None] = lambda s: None) -> Outcome:
    """One method on one trial, as the coordinator runs a fetch: scan and detect, ground, drive, (ours) detect again
    from where it stands and re-check the reach against the detections (thesis Figs. 4.3 and 4.9, eq. 4.4),
    re-grounding below the threshold (out of re-groundings, try the grasp from where it stands: the arm may reach
    further than the ring promises), grasp. Ours grounds again after a failed grasp, without the grasp type that
    failed and from the object's detection after it (the grasp may have moved it), up to the coordinator's
    attempts, and without a type whose goal the base cannot reach; when the clutter it saw and the types left
    leave no grounding, it grounds once more as on an empty surface (every type open where square to the target,
    none excluded). Each grounding of ours is passed to heard() (ground())."""
    sim.reset(m.ResetRequest(inline=trial.scenario()))
    found = scan(sim, trial)
    if found is None:
        return Outcome(trial.index, trial.env, method, False, "not seen from any scan pose", "scan")
    seen, others = found
    sightings = [seen]
    known = remember({}, others)
    detected = (seen.x, seen.y)
    times: list[float] = []
    reach_s, fallbacks, regroundings, attempts, people_regroundings = 0.0, 0, 0, 0, 0
    failed: tuple[FailedFrom, ...] = ()
    ours = method in ("ours", "ours-pose")

    goal: Goal | None = None

    def outcome(success: bool, reason: str, phase: str, reached: bool = True) -> Outcome:
        closest = sim.closest_person if math.isfinite(sim.closest_person) else None
        return Outcome(trial.index, trial.env, method, success, reason, phase, regroundings, tuple(times), reach_s if reached else None,
                       fallbacks, detected, sim.state().pose, None if goal is None else goal.pose,
                       () if goal is None or goal.region is None else tuple(Point2.pairs(goal.region.polygon)), people_regroundings, closest,
                       sim.closer_moves)

    unseen = False  # the people left no grounding, or only one the base cannot reach: ground once without them, as the coordinator does
    relax = 0  # the clutter model left no grounding: ground once without its conservative part (the top grasp's sweep), then as on an empty surface, keeping what failed
    while True:
        robot = sim.localise().pose
        around = people_seen(sim) if ours and people_regroundings and not unseen else []  # re-grounding after a person blocked the way
        clutter = [] if relax > 1 else clutter_boxes(trial, known.values())
        unseen = False
        t = time.perf_counter()
        try:
            goal = ground(method, sim, trial, seen, robot, samples, clutter, around, (), failed, relax == 0, heard)
        except DomainError as exc:
            times.append(time.perf_counter() - t)
            if around:
                unseen = True
                continue
            if clutter:  # the clutter model is conservative: ground again with less of it
                relax, regroundings = relax + 1, regroundings + 1
                continue
            return outcome(False, f"no grounding: {exc}", "ground", attempts > 0)
        times.append(time.perf_counter() - t)
        relax = 0
        try:
            duration, fell_back, blocked_by = drive(sim, goal)
        except SimFailure as exc:
            if around:
                unseen = True
                continue
            if ours and len(goal.open_types) == 1:  # the base cannot get where this type works from there: ground for it elsewhere, or for another
                failed, regroundings = failed + (FailedFrom(goal.open_types[0], bearing(goal.pose, seen)),), regroundings + 1
                continue
            return outcome(False, f"cannot drive there: {exc.message}", "drive", attempts > 0)
        reach_s, fallbacks = reach_s + duration, fallbacks + fell_back
        if blocked_by:
            if people_regroundings >= MAX_PEOPLE_REGROUNDINGS:
                return outcome(False, f"{blocked_by} stood in the way for longer than the patience, {people_regroundings + 1} times", "people")
            people_regroundings += 1
            continue
        if ours:
            again = redetect(sim, trial)
            if again is not None:
                sightings.append(again[0])
                seen = mean_point(sightings)
                known = remember(known, again[1])
            check = reach_check(sim.localise().pose, seen, sim_profile(), goal.e, goal.open_types)
            if not check.grasp_here and regroundings < DEFAULTS.max_regroundings:
                regroundings += 1
                continue
        attempts += 1
        try:
            sim.grasp(m.GraspRequest(trial.obj.name))
        except SimFailure as exc:
            if ours and attempts < DEFAULTS.max_grasp_attempts:
                regroundings += 1
                if len(goal.open_types) == 1:  # this type does not work from here: ground for it elsewhere, or for another
                    failed += (FailedFrom(goal.open_types[0], bearing(sim.localise().pose, seen)),)
                again = redetect(sim, trial)  # the failed grasp may have moved the object, and the clutter
                if again is not None:
                    seen, sightings = again[0], [again[0]]
                    known = remember(known, again[1])
                continue
            return outcome(False, f"grasp failed: {exc.message}", f"grasp: {exc.phase or 'motion'}")
        return outcome(True, "grasped", "")


def finished(done: Iterable[Outcome], methods: Sequence[str]) -> list[Outcome]:
    """The outcomes of the trials that every one of `methods` finished, the first of each (trial, method) kept
    (several runs on one outcomes file may both have finished a trial), in trial order then the methods' order."""
    first: dict[tuple[int, str], Outcome] = {}
    for o in done:
        if o.method in methods:
            first.setdefault((o.trial, o.method), o)
    trials = sorted({k for k, _ in first})
    return [first[(k, x)] for k in trials if all((k, y) in first for y in methods) for x in methods]


def every_method(trial: Trial, methods: Sequence[str], samples: int) -> list[Outcome]:
    """Every method on one trial, in a simulator of its own: PyBullet's contacts and physics depend on what ran in
    its world before (its broadphase keeps a history), so a trial sharing a world with the trials before it would
    give what the order of trials in a process decides, which --jobs leaves to chance."""
    sim = Simulation()
    try:
        return [run_trial(sim, trial, method, samples) for method in methods]
    finally:
        sim.close()


def run_trials(trials: Iterable[Trial], methods: Iterable[str] = METHODS, samples: int = 1000, tick: Callable[[], None] = lambda: None,
               done: Iterable[Outcome] = (), record: Callable[[Outcome], None] = lambda o: None, until: float = math.inf,
               jobs: int = 1) -> list[Outcome]:
    """Every method on every trial, begun in the order of the trials' indices (round-robin over the maps, so that a
    run cut short covers each alike), in `jobs` processes side by side (1: this one), each trial in a world of its
    own (every_method); the outcomes of trials already `done` by every method (finished()) are taken as they are.
    The outcomes of each new trial are passed to record() as it ends, then tick(). No trial is begun after the time.monotonic() `until`:
    the outcomes then hold the trials finished, in trial order."""
    methods = list(methods)
    out = finished(done, methods)
    have = {o.trial for o in out}
    todo = iter(sorted((t for t in trials if t.index not in have), key=lambda t: t.index))

    def take(outcomes: list[Outcome]) -> None:
        out.extend(outcomes)
        for o in outcomes:
            record(o)
        tick()

    if jobs == 1:
        for trial in todo:
            if time.monotonic() >= until:
                break
            take(every_method(trial, methods, samples))
    else:
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            running: set[Future[list[Outcome]]] = set()

            def begin() -> None:
                trial = next(todo, None) if time.monotonic() < until else None
                if trial is not None:
                    running.add(pool.submit(every_method, trial, methods, samples))

            for _ in range(jobs):
                begin()
            while running:
                ended, _ = wait(running, return_when=FIRST_COMPLETED)
                for f in ended:
                    running.discard(f)
                    take(f.result())
                    begin()
    return sorted(out, key=lambda o: (o.trial, methods.index(o.method)))


def stats(outcomes: list[Outcome]) -> dict:
    """Success rate, re-groundings per task, grounding wall time, mean time to reach and pose fall-backs of some runs."""
    reached = [o.reach_s for o in outcomes if o.reach_s is not None]
    ground_s = [t for o in outcomes for t in o.ground_s]
    phases = sorted({o.phase for o in outcomes if not o.success})
    return {
        "trials": len(outcomes),
        "success": sum(o.success for o in outcomes) / len(outcomes),
        "failures": {p: sum(o.phase == p for o in outcomes if not o.success) for p in phases},
        "regroundings_per_task": sum(o.regroundings for o in outcomes) / len(outcomes),
        "people_regroundings_per_task": sum(o.people_regroundings for o in outcomes) / len(outcomes),
        "human_clearance_min": min(near) if (near := [o.closest_person for o in outcomes if o.closest_person is not None]) else None,
        "human_collisions": sum(o.closest_person is not None and o.closest_person < 0 for o in outcomes),
        "base_moves_within_clearance": sum(o.closer_moves for o in outcomes),
        "grounding": percentiles(ground_s) if ground_s else None,
        "reach_s": float(np.mean(reached)) if reached else None,
        "pose_fallbacks": sum(o.pose_fallbacks for o in outcomes),
    }


def saving(outcomes: list[Outcome]) -> float | None:
    """1 - time to reach the region / time to reach the exact pose (ours), over the trials where both got there."""
    region = {o.trial: o.reach_s for o in outcomes if o.method == "ours" and o.reach_s is not None}
    pose = {o.trial: o.reach_s for o in outcomes if o.method == "ours-pose" and o.reach_s is not None}
    both = region.keys() & pose.keys()
    return 1.0 - sum(region[k] for k in both) / sum(pose[k] for k in both) if both else None


def summarise(outcomes: list[Outcome], targets: dict[str, float] = TARGETS) -> dict:
    """The figures of `srs bench fetch`: per method overall and per map, the region's saving, ours against the
    sampling placer's grounding time, and the targets with whether each is met."""
    envs = [e for e in ENVIRONMENTS if any(o.env == e for o in outcomes)]
    methods = [x for x in METHODS if any(o.method == x for o in outcomes)]
    by_method = {x: {"all": stats([o for o in outcomes if o.method == x]), **{e: stats([o for o in outcomes if o.method == x and o.env == e]) for e in envs}} for x in methods}
    savings = {"all": saving(outcomes), **{e: saving([o for o in outcomes if o.env == e]) for e in envs}}
    figures: dict = {"trials": len({o.trial for o in outcomes}), "methods": by_method, "region_vs_pose_saving": savings, "targets": targets}
    met: dict = {}
    if "ours" in by_method:
        met["ours_success"] = by_method["ours"]["all"]["success"] >= targets["ours_success"]
        met["ours_no_worse_than_baselines"] = all(by_method["ours"][e]["success"] >= by_method[b][e]["success"] for e in envs for b in BASELINES if b in by_method)
        if "grounding_p50_ms" in targets and by_method["ours"]["all"]["grounding"]:
            met["grounding_p50_ms"] = by_method["ours"]["all"]["grounding"]["p50_ms"] <= targets["grounding_p50_ms"]
    if savings["all"] is not None and "region_vs_pose_saving" in targets:
        met["region_vs_pose_saving"] = savings["all"] >= targets["region_vs_pose_saving"]
    if "ours" in by_method and "sampling" in by_method and by_method["ours"]["all"]["grounding"] and by_method["sampling"]["all"]["grounding"]:
        ours, sampler = by_method["ours"]["all"]["grounding"], by_method["sampling"]["all"]["grounding"]
        figures["grounding_speedup_vs_sampling"] = {"p50": sampler["p50_ms"] / ours["p50_ms"], "mean": sampler["mean_ms"] / ours["mean_ms"]}
        met["grounding_speedup_vs_sampling"] = figures["grounding_speedup_vs_sampling"]["p50"] >= targets["grounding_speedup_vs_sampling"]
    figures["met"] = met
    return figures


def table(figures: dict) -> Table:
    """The figures as a table: one row per map and method."""
    out = Table(title=f"srs bench fetch: {figures['trials']} trials")
    people = any(s["human_clearance_min"] is not None for by_env in figures["methods"].values() for s in by_env.values())
    for col in ("map", "method", "success", "regroundings/task", "grounding p50 ms", "p99 ms", "reach s", "pose fall-backs",
                *(("people regroundings/task", "human clearance min m", "collisions") if people else ()), "failures"):
        out.add_column(col, justify="left" if col in ("map", "method") else "right")
    for env in ("all", *ENVIRONMENTS):
        for method, by_env in figures["methods"].items():
            if env not in by_env:
                continue
            s = by_env[env]
            g = s["grounding"]
            out.add_row(env, method, f"{s['success']:.1%} of {s['trials']}", f"{s['regroundings_per_task']:.2f}",
                        f"{g['p50_ms']:.2f}" if g else "-", f"{g['p99_ms']:.2f}" if g else "-",
                        f"{s['reach_s']:.1f}" if s["reach_s"] is not None else "-", str(s["pose_fallbacks"]),
                        *((f"{s['people_regroundings_per_task']:.2f}",
                           f"{s['human_clearance_min']:.2f}" if s["human_clearance_min"] is not None else "-",
                           str(s["human_collisions"])) if people else ()),
                        ", ".join(f"{p} {k}" for p, k in s["failures"].items()) or "-")
        out.add_section()
    return out
