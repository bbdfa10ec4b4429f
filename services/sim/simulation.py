"""The simulator core: one scenario in PyBullet, its clock and the robot's actions (docs/design.md §5).

Every action is kinematic (no physics stepping) and advances the sim clock by its modelled duration,
so the simulation runs far faster than wall time; with a pace (real-time factor) navigation instead
drives its path over wall time in small steps and `stop` can interrupt it. One lock serialises all
access (PyBullet is not thread-safe); a drive among walkers takes it per step only, paced or not, so other calls,
`stop` and the other robots of a shared world are served meanwhile (timeline.py: their one clock). Failures raise SimFailure with an RPC error code and the reason.
"""

from __future__ import annotations

import functools
import math
import threading
import time
import uuid
from collections.abc import Callable, Sequence

import numpy as np
import pybullet as p
from shapely.geometry import Point, Polygon

from services.sim.crowd import CLEARANCE, DT, PATIENCE_S, CrowdDrive, Moments, gap, moments, stand_among
from services.sim.detection import visible
from services.sim.errors import SimFailure
from services.sim.grasp_motion import Failed, GraspMotion, furthest
from services.sim.grasping import GRASP_TYPES
from services.sim.human import HumanWalk, People
from services.sim.navigation import Disc, NavMap, Path
from services.sim.robot import ARM_PARK, BASE_RADIUS
from services.sim.timeline import Timeline
from services.sim.timing import TimeModel
from services.sim.world import World
from shared.environment import Environment, GraspableObject, Scenario, load_environment, load_scenario
from shared.geometry import Point2, Pose2D, wrap_deg
from shared.messages import sim as m

YAW_NOISE_DEG = 1.0
DELIVER_RANGE = 1.0
TRAY_CLEARANCE = 0.015
PACE_STEP_S = 0.05
"""Wall seconds between two moves of a paced base along its path."""
STOP_WAIT_S = 0.5
"""How long `stop` waits for the interrupted drive to come to rest (one step is enough)."""
WATCH_PERIOD_S = 0.1
"""Simulated seconds between two moments of a motion shown to a watcher (10 Hz of sim time)."""
WALK_HUMAN = "person"
"""The name of the person walk_human starts (one at a time: a new walk replaces theirs)."""
MIN_WALK_SPEED = 0.01
"""m/s: a person slower than this is not walking (and a walk at a speed near 0 would end at an infinite time)."""
Watcher = Callable[[float, bool], None]
"""Told (under the action lock) the sim time of each moment of a motion, and whether the arm moved."""


def disc(rng: np.random.Generator, radius: float) -> tuple[float, float]:
    """A uniform random offset inside a disc of the given radius."""
    r = radius * math.sqrt(rng.uniform())
    a = rng.uniform(0.0, 2.0 * math.pi)
    return r * math.cos(a), r * math.sin(a)


def checked_scenario(req: m.ResetRequest) -> tuple[Scenario, Environment]:
    """The scenario a reset asks for and its map, every object on furniture of the map (SimFailure if not)."""
    if (req.inline is None) == (not req.scenario):
        raise SimFailure("bad_request", "give exactly one of scenario (a name) and inline (a Scenario)")
    try:
        scenario = req.inline if req.inline is not None else load_scenario(req.scenario)
        env = load_environment(scenario.env)
    except ValueError as exc:
        raise SimFailure("not_found", str(exc)) from exc
    parents = {f.name for f in env.furniture}
    for obj in scenario.truth:
        if obj.parent not in parents:
            raise SimFailure("bad_request", f"object {obj.name} stands on unknown furniture {obj.parent!r} of {env.name}")
    return scenario, env


class Simulation:
    """A running scenario: world, navigation map, noise generator, clock, what is held and on the tray.
    `pace` is the real-time factor of navigation (wall seconds per sim second = 1/pace); 0 is at once."""

    def __init__(self, gui: bool = False, time_model: TimeModel = TimeModel(), pace: float = 0.0) -> None:
        if not (math.isfinite(pace) and pace >= 0.0):
            raise ValueError(f"pace must be a finite number >= 0, got {pace}")
        self.gui = gui
        self.time = time_model
        self.pace = pace
        self.lock = threading.RLock()
        self.driving = threading.Lock()
        self.stop_flag = threading.Event()
        self.moving = False
        self.world: World | None = None
        self.nav: NavMap | None = None
        self.scenario: Scenario | None = None
        self.truth: dict[str, GraspableObject] = {}
        self.sim_time = 0.0
        self.rng = np.random.default_rng(0)
        self.holding: str | None = None
        self.grip: tuple[tuple[float, float, float], tuple[float, float, float, float]] | None = None
        self.tray: list[str] = []
        self.world_people = People()
        """The world's people (a fleet's robots share them): see `people`."""
        self.closest_person = math.inf
        """The smallest gap (m, edge to edge) between the base and a person since the reset."""
        self.closer_moves = 0
        """Steps since the reset where the base's own move left it within CLEARANCE of a person, nearer than standing."""
        self.epoch_ns = 0
        """The wall-clock time (ns) that sim time 0 of this scenario stands for on the logs' timeline."""
        self.watch: Watcher | None = None
        self.fellows: Callable[[], list[HumanWalk]] = list
        """The other robots of a shared world as walkers standing where they are now (fleet.py sets it): navigation
        keeps its clearance from them as from people, looking again at every paced step."""
        self.drive: tuple[float, CrowdDrive] | None = None
        """The drive among walkers under way and when it was committed (monotonic wall s): in a shared world a robot
        whose drive was committed later gets off its way ahead (fleet.py), so two head-on in a narrow passage pass."""
        self.way_among: Callable[[m.NavigateRequest, Pose2D], tuple[Path, Pose2D, float]] = lambda req, start: (*self.route(req, start), 0.0)
        """A drive's first way from `start` and the sim seconds to stand before setting out on it: on the map, or in a
        shared world planned with the other robots (fleet.py: round those standing, let a moving one's track by)."""
        self.carried_by_others: Callable[[], dict[str, str]] = dict
        """In a shared world, the objects the other robots hold or carry and which robot: none to detect or grasp."""
        self.timeline: Timeline | None = None
        """In a shared world, its one clock (fleet.py sets it): an idle robot joins the world's now at its next call,
        and drives are stepped in clock order."""
        self.boot = uuid.uuid4().hex[:12]
        """This process's restart identity, in every state (a restarted simulator has a new one)."""

    # ---- set-up -------------------------------------------------------------------------------

    def reset(self, req: m.ResetRequest) -> m.ResetReply:
        """Load a scenario (by name or inline): build its world, place the truth objects and the robot."""
        scenario, env = checked_scenario(req)
        parents = {f.name: f.h for f in env.furniture}
        self.stop_flag.set()
        with self.driving, self.lock:
            self._build(env)
            assert self.world is not None and self.nav is not None
            for obj in scenario.truth:
                self.world.add_object(obj, parents[obj.parent] + obj.h / 2)
            hit = self.nav.blocker(scenario.robot.x, scenario.robot.y)
            if hit is not None:
                raise SimFailure("bad_request", f"robot start ({scenario.robot.x:.2f}, {scenario.robot.y:.2f}) collides with {hit}")
            self.begin(scenario, {o.name: o for o in scenario.truth}, scenario.robot, scenario.seed)
            return m.ResetReply(scenario.name, env.name, scenario.robot, [o.name for o in scenario.truth], 0.0, 0.0)

    def begin(self, scenario: Scenario, truth: dict[str, GraspableObject], start: Pose2D, seed: int, epoch_ns: int | None = None) -> None:
        """Start this robot on a loaded world: its clock at 0 (at `epoch_ns` on the logs' timeline, default now and
        never back in time from the last run), nothing held, the arm parked, the base at `start`. A fleet's robots
        share one `truth` (and world) and each begin on their own start and noise seed."""
        assert self.world is not None
        self.scenario, self.truth = scenario, truth
        self.rng = np.random.default_rng(seed)
        self.epoch_ns = max(time.time_ns(), self.clock_ns() + 1_000_000) if epoch_ns is None else epoch_ns
        self.sim_time = 0.0
        self.holding, self.grip, self.tray, self.human_name = None, None, [], None
        self.world_people.epoch_ns = self.epoch_ns  # the walks timed on this clock as they are: no wall-clock shift to round them
        self.people = [HumanWalk.of(w) for w in scenario.people]  # a shared world's people go back to the scenario's too
        self.closest_person, self.closer_moves = math.inf, 0
        self.world.robot.set_arm(ARM_PARK)
        self.world.robot.set_base(start)

    def wait(self, seconds: float) -> None:
        """Stand still for `seconds` of sim time (a fleet robot waiting for a task or for another to pass)."""
        with self.lock:
            self._advance(max(0.0, seconds))

    def _build(self, env: Environment) -> None:
        """A fresh world for a new map; the same map reuses its world and only clears its objects."""
        if self.world is not None and self.world.env == env:
            for name in list(self.world.objects):
                self.world.remove_object(name)
            return
        if self.world is not None:
            self.world.close()
        self.world = World(env, gui=self.gui)
        self.nav = NavMap(env, BASE_RADIUS)

    def _ready(self) -> World:
        """The world, or SimFailure when no scenario has been reset yet; in a shared world a robot not driving first
        joins the world's now (it stood meanwhile, and the people walked on as the others' actions moved them)."""
        if self.world is None or self.scenario is None:
            raise SimFailure("unavailable", "no scenario loaded: call reset first")
        if self.timeline is not None and not self.driving_now and not self.moving:
            self.sim_time += max(0, self.timeline.now_ns() - self.clock_ns()) / 1e9
        return self.world

    @property
    def driving_now(self) -> bool:
        """Whether a drive among walkers is under way (its clock moves step by step)."""
        return self.drive is not None

    def planning(self) -> tuple[NavMap, Environment, Pose2D]:
        """What a drive planned outside the world's lock needs, read under it: the navigation map, the map's
        environment and where the base is now (SimFailure before a reset)."""
        with self.lock:
            world = self._ready()
            assert self.nav is not None
            return self.nav, world.env, world.robot.base_pose()

    def base_pose(self) -> Pose2D | None:
        """Where the base is now, read under the world's lock (None before a scenario is loaded)."""
        with self.lock:
            return self.world.robot.base_pose() if self.world is not None else None

    def _advance(self, duration: float, people_done: bool = False) -> float:
        """Move the sim clock on by an action's duration (the people walking on meanwhile, standing aside for the
        base where it is, unless the action moved them already); returns the duration."""
        if self.people and not people_done and self.world is not None:
            base = self.world.robot.base_pose()
            walks, closest = stand_among(self.people, (base.x, base.y), self.sim_time, duration, BASE_RADIUS)
            self.people, self.closest_person = list(walks), min(self.closest_person, closest)
        self.sim_time += duration
        return duration

    @property
    def people(self) -> list[HumanWalk]:
        """The scenario's walkers and the person walk_human started, on this robot's clock (a copy): navigation yields
        to them all, and in a shared world every robot sees them, whichever robot's call started them."""
        return self.world_people.seen_from(self.epoch_ns)

    @people.setter
    def people(self, walks: list[HumanWalk]) -> None:
        self.world_people.set_from(self.epoch_ns, walks)

    @property
    def human_name(self) -> str | None:
        """Which of the people walk_human started."""
        return self.world_people.human_name

    @human_name.setter
    def human_name(self, name: str | None) -> None:
        self.world_people.human_name = name

    @property
    def human(self) -> HumanWalk | None:
        """The person walk_human started, as they walk now (None if none)."""
        return next((w for w in self.people if w.name == self.human_name), None) if self.human_name else None

    def clock_ns(self, sim_time: float | None = None) -> int:
        """Where sim time `sim_time` (default now) lies on the logs' timeline: the epoch plus the sim time."""
        return self.epoch_ns + int(round((self.sim_time if sim_time is None else sim_time) * 1e9))

    def _show(self, sim_time: float, arm: bool = False) -> None:
        """Tell the watcher about a moment of a motion."""
        if self.watch is not None:
            self.watch(sim_time, arm)

    def close(self) -> None:
        """Stop any drive and disconnect PyBullet."""
        self.stop_flag.set()
        with self.driving, self.lock:
            if self.world is not None:
                self.world.close()
                self.world = None

    # ---- state --------------------------------------------------------------------------------

    def state(self) -> m.SimState:
        """Scenario, true pose, clock, held and tray objects, the person's position."""
        with self.lock:
            world = self._ready()
            assert self.scenario is not None
            human = self.human.position(self.sim_time) if self.human is not None else None
            return m.SimState(self.scenario.name, world.robot.base_pose(), self.sim_time, self.holding, list(self.tray), human,
                              self.clock_ns(), self.boot)

    def localise(self) -> m.LocaliseReply:
        """The true base pose plus noise up to e_nav (and a small heading error)."""
        with self.lock:
            world = self._ready()
            assert self.scenario is not None
            true = world.robot.base_pose()
            dx, dy = disc(self.rng, self.scenario.e_nav)
            dyaw = self.rng.uniform(-YAW_NOISE_DEG, YAW_NOISE_DEG)
            duration = self._advance(self.time.localise_s)
            return m.LocaliseReply(Pose2D(true.x + dx, true.y + dy, wrap_deg(true.yaw + dyaw)), duration, self.sim_time)

    # ---- navigation ---------------------------------------------------------------------------

    def navigate(self, req: m.NavigateRequest) -> m.NavigateReply:
        """Drive along a collision-free path to an exact pose, or until entering a region; the base ends
        within e_nav of the goal (execution error), or where it got to if `stop` interrupts a paced drive."""
        if (req.pose is None) == (req.region is None):
            raise SimFailure("bad_request", "give exactly one of pose and region")
        values = [req.pose.x, req.pose.y, req.pose.yaw] if req.pose is not None else [c for pt in req.region.polygon for c in (pt.x, pt.y)]  # type: ignore[union-attr]
        if not all(math.isfinite(v) for v in values):
            raise SimFailure("bad_request", "non-finite coordinate in the navigation goal")
        if not self.driving.acquire(blocking=False):
            raise SimFailure("unavailable", "the base is already navigating: stop it first")
        try:
            with self.lock:
                world = self._ready()
                start = world.robot.base_pose()
                path, goal, wait = self.way_among(req, start)
                assert self.nav is not None
                exact = req.pose is not None
                turn = wrap_deg(goal.yaw - start.yaw)
                duration = self.time.travel(path.length, turn, exact)
                self.stop_flag.clear()
                fellows = self.fellows()
                walks = [*self.people, *fellows]
                watch = (Polygon(Point2.pairs(req.region.polygon)) if req.region is not None else Point(goal.x, goal.y)) if req.watch_people else None
                crowd = CrowdDrive(path, goal, start, exact, self.time, self.sim_time, walks, self.nav,
                                   functools.partial(self._round, req), req.patience_s or PATIENCE_S, watch,
                                   frozenset(w.name for w in fellows), wait) if walks else None
            if crowd is not None:
                return self._among_people(crowd)
            driven = self._drive(start, path, turn, duration)
            with self.lock:
                if driven < duration:
                    done = path.prefix(self.time.progress(driven, path.length, turn))
                    return m.NavigateReply(world.robot.base_pose(), Point2.of(done.points), done.length, exact, driven, self.sim_time, "stopped")
                self._place_base(goal)
                return m.NavigateReply(goal, Point2.of(path.points), path.length, exact, duration, self.sim_time)
        finally:
            self.driving.release()

    def _among_people(self, crowd: CrowdDrive) -> m.NavigateReply:
        """The move with people walking about (crowd.py), at once or paced over wall time like any drive: the base
        yields to keep CLEARANCE from them, drives round those who stand in its way, and stops for good, outcome
        "blocked", after PATIENCE_S without progress; the closest gap is kept for the reports."""
        assert self.world is not None
        sim0, wall0 = self.sim_time, time.monotonic()
        with self.lock:
            self.moving = self.pace > 0.0
            self.drive = (time.monotonic(), crowd)
        try:
            going, stopped = True, False
            while going and not stopped:
                if self.pace > 0.0:
                    stopped = self.stop_flag.wait(PACE_STEP_S)
                elif self.timeline is not None:  # unpaced in a shared world: one step at a time, in clock order
                    self.timeline.wait_turn(self)
                    stopped = self.stop_flag.is_set()
                with self.lock:
                    people = self.people  # the world's people as the other robots' drives left them, the robots after
                    crowd.people[:] = [*people, *self.fellows()]  # where the other robots got to meanwhile
                    until = sim0 + (time.monotonic() - wall0) * self.pace if self.pace > 0.0 else crowd.t + DT if self.timeline else math.inf
                    while going and crowd.t < until - 1e-9:
                        going = crowd.step()
                        if self.watch is not None:
                            self.world.robot.set_base(crowd.pose())
                            self._show(crowd.t)
                    self.world.robot.set_base(crowd.pose())
                    self._carry()
                    self._advance(crowd.t - self.sim_time, people_done=True)
                    self.people = crowd.people[:len(people)]
                if self.timeline is not None:
                    self.timeline.moved()
        finally:
            with self.lock:
                self.moving, self.drive = False, None
            if self.timeline is not None:
                self.timeline.moved()
        with self.lock:
            self.closest_person = min(self.closest_person, crowd.closest)
            self.closer_moves += crowd.closer_moves
            trail = crowd.trail()
            length = sum(math.dist(a, b) for a, b in zip(trail, trail[1:]))
            exact, duration = crowd.exact, crowd.t - sim0
            person, robot = (d if math.isfinite(d) else None for d in (crowd.closest, crowd.closest_robot))
            if not crowd.arrived:
                outcome: m.NavigateOutcome = ("entered" if crowd.entered_by else "blocked_by_robot" if crowd.blocked_by in crowd.robots
                           else "blocked" if crowd.blocked_by else "stopped")
                return m.NavigateReply(self.world.robot.base_pose(), Point2.of(trail), length, exact, duration, self.sim_time,
                                       outcome, crowd.entered_by or crowd.blocked_by, person, robot)
            self._place_base(crowd.goal)
            here = self.world.robot.base_pose()
            if gap((here.x, here.y), crowd.people, self.sim_time, BASE_RADIUS)[0] < min(CLEARANCE, crowd.closest_now()):
                self.world.robot.set_base(crowd.goal)  # the execution error never puts the base nearer to a person
                self._carry()
            return m.NavigateReply(crowd.goal, Point2.of(trail), length, exact, duration, self.sim_time, closest_person=person,
                                   closest_robot=robot)

    def _round(self, req: m.NavigateRequest, here: Pose2D, discs: Sequence[Disc]) -> tuple[Path, Pose2D] | None:
        """A new way to a navigation goal from `here` around discs standing on the map, or None if they leave none."""
        assert self.nav is not None
        try:
            return self.route(req, here, self.nav.avoiding(discs))
        except SimFailure:
            return None

    def route(self, req: m.NavigateRequest, start: Pose2D, nav: NavMap | None = None) -> tuple[Path, Pose2D]:
        """The planned path of a valid request and its goal pose (a region's heading is set where it is entered), on
        the map or on `nav` (the map with people on it)."""
        nav = nav or self.nav
        assert nav is not None
        if req.pose is not None:
            return nav.to_pose((start.x, start.y), (req.pose.x, req.pose.y)), req.pose
        assert req.region is not None
        if len(req.region.polygon) < 3:
            raise SimFailure("bad_request", f"a region needs at least 3 vertices, got {len(req.region.polygon)}")
        path = nav.into_region((start.x, start.y), Polygon(Point2.pairs(req.region.polygon)))
        return path, Pose2D(*path.points[-1], self._region_heading(req.region, path.points[-1], start.yaw))

    def planned(self, req: m.NavigateRequest, step: float, wait: float = 0.0) -> Moments:
        """Where the base would be every `step` sim seconds of the move `req` from now on the map as it stands, after
        standing `wait` seconds (SimFailure if there is no way)."""
        with self.lock:
            start = self._ready().robot.base_pose()
            path, goal = self.route(req, start)
            return moments(path, wrap_deg(goal.yaw - start.yaw), req.pose is not None, self.time, self.sim_time, step, wait)

    def _drive(self, start: Pose2D, path: Path, turn: float, duration: float) -> float:
        """Spend the move's sim time: at once without a pace, else along the path in wall-time steps until done
        or stopped (the action lock held per step only). Returns the sim time driven."""
        if self.pace <= 0.0:
            with self.lock:
                self._sweep(start, path, turn, 0.0, duration)
                return self._advance(duration)
        t0, driven = time.monotonic(), 0.0
        with self.lock:
            self.moving = True
        try:
            while driven < duration:
                stopped = self.stop_flag.wait(PACE_STEP_S)
                with self.lock:
                    elapsed = min(duration, (time.monotonic() - t0) * self.pace)
                    self._sweep(start, path, turn, driven, elapsed, self.sim_time - driven)
                    driven += self._advance(elapsed - driven)
                    self._move_along(start, path, turn, driven)
                if stopped:
                    break
        finally:
            with self.lock:
                self.moving = False
        return driven

    def _sweep(self, start: Pose2D, path: Path, turn: float, t_from: float, t_to: float, sim0: float | None = None) -> None:
        """Show a watcher the base along the move from `t_from` to `t_to` seconds into it, every WATCH_PERIOD_S of sim
        time (`sim0`: the sim clock when the move began, default now)."""
        if self.watch is None:
            return
        sim0 = self.sim_time if sim0 is None else sim0
        k = math.floor(t_from / WATCH_PERIOD_S) + 1
        while k * WATCH_PERIOD_S < t_to:
            self._move_along(start, path, turn, k * WATCH_PERIOD_S)
            self._show(sim0 + k * WATCH_PERIOD_S)
            k += 1

    def _sweep_arm(self, q_to: tuple[float, ...], duration: float) -> None:
        """Show a watcher the arm moving evenly from where it is to `q_to` over `duration` sim seconds (carrying what
        it holds), then leave it at `q_to`."""
        assert self.world is not None
        robot = self.world.robot
        q_from = robot.arm()
        if self.watch is not None:
            steps = max(1, math.ceil(duration / WATCH_PERIOD_S))
            for k in range(1, steps):
                f = k / steps
                robot.set_arm([a + (b - a) * f for a, b in zip(q_from, q_to, strict=True)])
                self._carry()
                self._show(self.sim_time + k * duration / steps, arm=True)
        robot.set_arm(q_to)

    def _replay_arm(self, segments: list[tuple[list[tuple[float, ...]], float]]) -> None:
        """Show a watcher a motion that has run: the arm along each segment's joint path, evenly over the segment's
        sim seconds from now (kinematically, no physics), then back where the motion left it."""
        if self.watch is None or self.world is None:
            return
        robot, t = self.world.robot, self.sim_time
        end = robot.arm()
        for path, duration in segments:
            steps = max(1, math.ceil(duration / WATCH_PERIOD_S))
            for k in range(1, steps + 1):
                robot.set_arm(path[max(0, math.ceil(k * len(path) / steps) - 1)])
                self._show(t + k * duration / steps, arm=True)
            t += duration
        robot.set_arm(end)

    def _move_along(self, start: Pose2D, path: Path, turn: float, elapsed: float) -> None:
        """Put the base where a move has taken it `elapsed` sim seconds in (no noise), carrying what is held."""
        assert self.world is not None
        s = self.time.progress(elapsed, path.length, turn)
        x, y = path.prefix(s).points[-1]
        self.world.robot.set_base(Pose2D(x, y, wrap_deg(start.yaw + s * turn)))
        self._carry()

    def stop(self) -> m.StopReply:
        """Interrupt the paced drive in progress through its stop flag (never waiting on the action lock for the
        drive to finish); the base stays where it got to. `stopped` says whether a drive was under way."""
        with self.lock:
            moving = self.moving
        self.stop_flag.set()
        if moving and self.driving.acquire(timeout=STOP_WAIT_S):
            self.driving.release()
        with self.lock:
            world = self._ready()
            return m.StopReply(moving, world.robot.base_pose(), 0.0, self.sim_time)

    def halt(self) -> None:
        """Stop a paced drive under way without waiting for anything (safe in a Zenoh callback): it ends "stopped"."""
        self.stop_flag.set()

    @staticmethod
    def _region_heading(region: m.RegionGoal, at: tuple[float, float], current: float) -> float:
        """Heading on entering a region: face the given point with the working direction, else the fixed yaw,
        else keep the current heading."""
        if region.face is not None:
            bearing = math.degrees(math.atan2(region.face[1] - at[1], region.face[0] - at[0]))
            return wrap_deg(bearing + region.working_direction_deg)
        return region.yaw if region.yaw is not None else current

    def _place_base(self, goal: Pose2D) -> None:
        """Put the base at the goal plus execution noise (dropped if it would collide); carry what is held."""
        assert self.world is not None and self.nav is not None and self.scenario is not None
        dx, dy = disc(self.rng, self.scenario.e_nav)
        noisy = Pose2D(goal.x + dx, goal.y + dy, wrap_deg(goal.yaw + self.rng.uniform(-YAW_NOISE_DEG, YAW_NOISE_DEG)))
        self.world.robot.set_base(noisy if self.nav.blocker(noisy.x, noisy.y) is None else goal)
        self._carry()

    def _carry(self) -> None:
        """Keep the held object fixed in the gripper."""
        if self.holding is None or self.grip is None or self.world is None:
            return
        robot = self.world.robot
        pos, orn = p.multiplyTransforms(*robot.link_pose(robot.gripper), *self.grip)
        self.world.move_object(self.holding, pos, orn)

    # ---- perception ---------------------------------------------------------------------------

    def detect(self, req: m.DetectRequest) -> m.DetectReply:
        """Objects in the camera frustum and in line of sight, located with noise up to e_obj."""
        with self.lock:
            world = self._ready()
            assert self.scenario is not None
            if req.object and req.object not in world.objects:
                raise SimFailure("not_found", f"no object {req.object!r} in the world")
            seen = []
            elsewhere = self.carried_by_others()
            for name, body in world.objects.items():
                if name == self.holding or name in self.tray or name in elsewhere:
                    continue
                pos = world.object_position(name)
                if visible(world.robot, (pos.x, pos.y, pos.z), body):
                    dx, dy = disc(self.rng, self.scenario.e_obj)
                    o = self.truth[name]
                    seen.append(m.Detection(name, o.cls, pos.x + dx, pos.y + dy, pos.z, o.l, o.w, o.h, o.yaw))
            duration = self._advance(self.time.detect_s)
            if req.object and req.object not in {d.name for d in seen}:
                pose = world.robot.base_pose()
                raise SimFailure("not_found", f"{req.object} is not in view from ({pose.x:.2f}, {pose.y:.2f}, {pose.yaw:.0f} deg)")
            return m.DetectReply(seen, duration, self.sim_time)

    def sense_human(self) -> m.HumanReply:
        """Where the people are now, with their velocities: the walk_human person (else the nearest walker) in
        the first fields, everyone in `people`."""
        with self.lock:
            world = self._ready()
            everyone = self.people
            if not everyone:
                raise SimFailure("not_found", "no person in the scene: start one with walk_human")
            base = world.robot.base_pose()
            first = self.human or min(self.people, key=lambda w: math.dist(w.position(self.sim_time), (base.x, base.y)))
            x, y = first.position(self.sim_time)
            seen = [m.PersonSeen(w.name, *w.position(self.sim_time), *w.velocity(self.sim_time), w.radius, w.walking(self.sim_time)) for w in everyone]
            return m.HumanReply(x, y, first.radius, first.walking(self.sim_time), 0.0, self.sim_time, seen)

    def walk_human(self, req: m.HumanWalkRequest) -> m.HumanWalkReply:
        """Start a person walking a polyline."""
        if len(req.path) < 2 or not req.speed >= MIN_WALK_SPEED or not math.isfinite(req.speed) or req.delay_s < 0:
            raise SimFailure("bad_request", f"a walk needs at least 2 waypoints, a speed of at least {MIN_WALK_SPEED:g} m/s "
                                            "and a non-negative delay")
        with self.lock:
            self._ready()
            walk = HumanWalk(tuple(Point2.pairs(req.path)), req.speed, self.sim_time + req.delay_s, name=WALK_HUMAN)
            self.people = [w for w in self.people if w.name != WALK_HUMAN] + [walk]
            self.human_name = WALK_HUMAN
            length = sum(math.dist(a, b) for a, b in zip(walk.path, walk.path[1:]))
            return m.HumanWalkReply(walk.start_time, walk.start_time + length / walk.speed, 0.0, self.sim_time)

    # ---- manipulation -------------------------------------------------------------------------

    def grasp(self, req: m.GraspRequest) -> m.GraspReply:
        """Plan the grasp motion for the requested grasp type (or the first of front, top, left, right whose
        motion is collision-free), run it with physics for the close, lift and retreat, and keep the object in
        the gripper if it held. Each plan tried costs plan_s; a failed run costs the phases it got through."""
        with self.lock:
            world = self._ready()
            if self.holding is not None:
                raise SimFailure("bad_request", f"the gripper already holds {self.holding}")
            if req.object not in world.objects or req.object in self.tray:
                raise SimFailure("not_found", f"no object {req.object!r} to grasp")
            if (robot := self.carried_by_others().get(req.object)) is not None:
                raise SimFailure("not_found", f"{req.object} is with robot {robot}, not there to grasp")
            motion = GraspMotion(world.robot, world.names, world.objects[req.object], self.truth[req.object].h)
            pos = world.object_position(req.object)
            reasons, phases_failed = [], []
            for gtype in (req.grasp_type,) if req.grasp_type else GRASP_TYPES:
                self._advance(self.time.plan_s)
                try:
                    plan = motion.plan(gtype)
                except Failed as exc:
                    reasons.append(str(exc))
                    phases_failed.append(exc.phase)
                    continue
                try:
                    phases, self.grip = motion.run(plan, self.time)
                except Failed as exc:
                    self._advance(sum(ph.duration_s for ph in exc.done))
                    raise SimFailure("unreachable", f"{req.object} not grasped: {exc}", exc.phase) from exc
                self.holding = req.object
                paths = {"to pre-grasp": plan.to_pregrasp, "approach": plan.approach, "close": plan.approach[-1:],
                         "lift": plan.lift, "retreat": plan.back + plan.retreat}
                self._replay_arm([(paths[ph.name], ph.duration_s) for ph in phases if paths.get(ph.name)])
                self._advance(sum(ph.duration_s for ph in phases))
                planned = m.GraspPhase("plan", self.time.plan_s * (len(reasons) + 1), "; ".join(reasons + [f"{gtype}: collision-free"]))
                done = [planned] + [m.GraspPhase(ph.name, ph.duration_s, ph.detail) for ph in phases]
                return m.GraspReply(req.object, gtype, list(plan.approach[-1]), sum(ph.duration_s for ph in done), self.sim_time, done)
            base = world.robot.base_pose()
            d = math.hypot(pos.x - base.x, pos.y - base.y)
            raise SimFailure("unreachable", f"{req.object} out of reach from ({base.x:.2f}, {base.y:.2f}, {base.yaw:.0f} deg), {d:.2f} m away: " + "; ".join(reasons), furthest(phases_failed))

    def put_on_tray(self) -> m.PutOnTrayReply:
        """Move the held object onto the tray and fold the arm."""
        with self.lock:
            world = self._ready()
            if self.holding is None:
                raise SimFailure("bad_request", "the gripper holds nothing")
            obj = self.truth[self.holding]
            self._sweep_arm(ARM_PARK, self.time.tray_s)
            tray_pos, tray_orn = world.robot.link_pose(world.robot.tray)
            world.move_object(self.holding, (tray_pos[0], tray_pos[1], tray_pos[2] + obj.h / 2 + TRAY_CLEARANCE), tray_orn)
            world.fix_object(self.holding)
            self.tray.append(self.holding)
            name, self.holding, self.grip = self.holding, None, None
            world.robot.set_arm(ARM_PARK)
            world.robot.set_fingers(0.0)
            duration = self._advance(self.time.tray_s)
            return m.PutOnTrayReply(name, list(self.tray), duration, self.sim_time)

    def deliver(self, req: m.DeliverRequest) -> m.DeliverReply:
        """Hand the tray's objects to the user at a place; the base must be within DELIVER_RANGE of it."""
        with self.lock:
            world = self._ready()
            try:
                place = world.env.place(req.place)
            except KeyError as exc:
                raise SimFailure("not_found", str(exc.args[0])) from exc
            if not self.tray:
                raise SimFailure("bad_request", "nothing on the tray to deliver")
            base = world.robot.base_pose()
            d = math.hypot(place.x - base.x, place.y - base.y)
            if d > DELIVER_RANGE:
                raise SimFailure("unreachable", f"{req.place} at ({place.x:.2f}, {place.y:.2f}) is {d:.2f} m away (at most {DELIVER_RANGE} m)")
            for name in self.tray:
                world.remove_object(name)
            delivered, self.tray = self.tray, []
            duration = self._advance(self.time.deliver_s)
            return m.DeliverReply(delivered, req.place, duration, self.sim_time)
