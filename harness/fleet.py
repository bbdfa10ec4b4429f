"""`srs bench fleet`: fetch tasks arriving at random (seeded) sim times in one home, served by 1, 2 and 4 robots
in one simulated world (services/sim/fleet.py), side by side in one run; the single robot is the baseline.

Each task goes to the robot with the earliest estimated finish (shared/dispatch.py, as `srs fetch` chooses on a
running fleet): when it is free (its queue's estimates), plus its drive to the object and the object's drive to
the user, planned on the navigation grid, plus the handling every robot needs alike (services/sim/estimate.py). A robot grounds its grasp region with the other robots' reserved regions (where they
are heading) and where they stand as obstacles (services/grounding/reserved.py), reserves its own until it
leaves, and yields before a move that would come within the fleet's clearance of another robot's track.
Robots are stepped in the order of their clocks, so every move is checked against the moves committed before
it. With nothing queued, a robot drives back to its parking place.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import deque
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import msgspec
import numpy as np
import shapely

from harness.fetch_trials import Trial, altitude, clutter_boxes, error_budget, place, scan_poses, scene, sim_profile
from services.grounding.grasp import GraspGrounding, ground_grasp
from services.grounding.obstacles import Capsule, Obstacles, Patch
from services.grounding.reserved import region_patches
from services.sim.errors import SimFailure
from services.sim.estimate import fetch_s
from services.sim.fleet import CLEARANCE, NEAR_MISS, Body, Fleet, Track, closest_approaches
from services.sim.navigation import FREE, NavMap
from services.sim.robot import BASE_RADIUS
from services.sim.simulation import Simulation
from shared.dispatch import Load, earliest_finish
from shared.environment import Scenario
from shared.errors import DomainError
from shared.fleet_margin import margin
from shared.geometry import Box, Point2, Point3D, Pose2D
from shared.hand_over import HAND_OVER_RADIUS
from shared.messages import sim as m
from shared.region_goal import region_goal

ENV = "salford-house"
USER = "order"
"""Where the user waits for what they asked for (a place of the map)."""
PARK = "charging"
TASKS = 20
MEAN_GAP_S = 60.0
"""Mean sim seconds between two tasks' arrivals (a Poisson stream)."""
ROBOTS = (1, 2, 4)
WAIT_S = 1.0
"""How long a robot yielding to another stands before it checks its move again."""
PATIENCE_S = 90.0
"""A move still crossing another robot's track after this much waiting fails its task."""
PARK_SPACING = 1.0
MAX_GRASPS = 2
MARGIN = margin(sim_profile(), sim_profile())
"""How far a robot's base centre keeps from where another robot stands or may stand."""
Tick = Callable[[], None]
Step = Generator[None, None, None]
T = TypeVar("T")


@dataclass(frozen=True)
class Task:
    """A fetch: the object (its truth and the KB's estimate, as in the trials) and when the user asks."""

    index: int
    arrival: float
    trial: Trial


@dataclass
class Done:
    """How a task ended: by which robot, when it was delivered (None if it failed) and why not."""

    task: Task
    robot: str
    delivered: float | None = None
    reason: str = ""


def make_tasks(n: int, seed: int, tick: Tick = lambda: None) -> list[Task]:
    """n fetches of milk boxes placed at random, reachable places of the map (fetch_trials.place), each its own
    object, arriving as a Poisson stream of mean gap MEAN_GAP_S."""
    rng = np.random.default_rng(seed)
    sim = Simulation()
    try:
        out: list[Task] = []
        t = 0.0
        while len(out) < n:
            trial = place(sim, len(out), ENV, rng)
            if any(o.trial.obj.parent == trial.obj.parent and math.dist((o.trial.obj.x, o.trial.obj.y), (trial.obj.x, trial.obj.y)) < 0.2
                   for o in out):
                continue  # one box per spot: two would stand in each other's grasp
            t += float(rng.exponential(MEAN_GAP_S))
            named = dataclasses.replace(trial, obj=msgspec.structs.replace(trial.obj, name=f"MilkBox{len(out)}"))
            out.append(Task(len(out), t, named))
            tick()
        return out
    finally:
        sim.close()


def reachable(nav: NavMap, seed: tuple[float, float]) -> np.ndarray:
    """The free cells of the map a base at `seed` can drive to (flood fill over the 8-neighbour grid)."""
    free = nav.state == FREE
    out = np.zeros_like(free)
    out[nav.cell(*seed)] = True
    while True:
        grown = out.copy()
        grown[1:, :] |= out[:-1, :]
        grown[:-1, :] |= out[1:, :]
        grown[:, 1:] |= out[:, :-1]
        grown[:, :-1] |= out[:, 1:]
        grown &= free
        if (grown == out).all():
            return out
        out = grown


def parking(fleet: Fleet, n: int) -> list[Pose2D]:
    """n places to park at, nearest the map's PARK place first (on a 0.25 m grid), at least PARK_SPACING apart,
    such that with the robots parked every other part of the home stays reachable from the user, and each parked
    robot can still drive to the user round the others."""
    sim = fleet.first
    assert sim.world is not None and sim.nav is not None
    env, nav = sim.world.env, sim.nav
    park, user = env.place(PARK), env.place(USER)
    whole = reachable(nav, (user.x, user.y))

    def fits(spots: list[tuple[float, float]]) -> bool:
        near = np.zeros_like(whole)
        for x, y in spots:
            near |= np.hypot(nav.cx - x, nav.cy - y) < MARGIN + BASE_RADIUS
        if (whole & ~near & ~reachable(fleet.around(spots), (user.x, user.y))).any():
            return False
        return all(reachable(fleet.around(spots[:k] + spots[k + 1:]), spot)[nav.cell(user.x, user.y)] for k, spot in enumerate(spots))

    spots: list[tuple[float, float]] = []
    cells = sorted(((i * 0.25, j * 0.25) for i in range(-24, 25) for j in range(-24, 25)), key=lambda c: math.hypot(*c))
    for dx, dy in cells:
        x, y = park.x + dx, park.y + dy
        if nav.blocker(x, y) is not None or any(math.dist((x, y), s) < PARK_SPACING for s in spots):
            continue
        if fits([*spots, (x, y)]):
            spots.append((x, y))
            if len(spots) == n:
                return [Pose2D(x, y, park.yaw) for x, y in spots]
    raise ValueError(f"room for only {len(spots)} robots to park near {PARK} without cutting the home in two")


class Run:
    """One fleet serving the tasks: the world, each robot's queue, reservations and the results."""

    def __init__(self, fleet: Fleet, parks: list[Pose2D], tasks: Sequence[Task]) -> None:
        self.fleet, self.parks = fleet, dict(zip(fleet.bodies, parks, strict=True))
        self.tasks = sorted(tasks, key=lambda t: t.arrival)
        self.queues: dict[str, deque[Task]] = {n: deque() for n in fleet.bodies}
        self.free_at = dict.fromkeys(fleet.bodies, 0.0)
        self.reserved: dict[str, shapely.Geometry] = {}
        self.done: list[Done] = []
        self.waited_s = 0.0
        self.profile = sim_profile()
        env = scene(ENV).env
        user = env.place(USER)
        self.user = (user.x, user.y)

    # ---- dispatch -----------------------------------------------------------------------------

    def dispatch(self, task: Task) -> str:
        """Queue `task` on the robot with the earliest estimated finish (shared/dispatch.py); returns its name."""
        obj = (task.trial.obj.x, task.trial.obj.y)
        reach = self.profile.layer_at(altitude(scene(ENV).env.piece(task.trial.obj.parent))).r_c
        loads = {}
        for name, body in self.fleet.bodies.items():
            busy = bool(self.queues[name]) or self.free_at[name] > task.arrival
            loads[name] = Load(max(0.0, self.free_at[name] - task.arrival), self.user if busy else body.track().position(task.arrival))

        def estimate(name: str, start: tuple[float, float]) -> float:
            sim = self.fleet.bodies[name].sim
            assert sim.nav is not None
            return fetch_s(sim.nav, sim.time, start, obj, reach, self.user, HAND_OVER_RADIUS)

        best, finish = earliest_finish(loads, estimate)
        self.queues[best].append(task)
        self.free_at[best] = task.arrival + finish
        return best

    # ---- one robot's moves --------------------------------------------------------------------

    def move(self, body: Body, req: m.NavigateRequest) -> Generator[None, None, m.NavigateReply]:
        """Drive when the whole timed move keeps clear of the other robots' tracks, round those standing still in
        the way, standing WAIT_S at a time (and letting the others go on) until it does; SimFailure past PATIENCE_S."""
        sim = body.sim
        plain, waited = sim.nav, 0.0
        try:
            while True:
                hit = self.fleet.clear_move(body.name, req)  # services/sim/fleet.py
                if hit is None:
                    break
                sim.nav = plain
                if waited >= PATIENCE_S:
                    raise SimFailure("unreachable", f"blocked: {hit[1]} stays in the way at t={hit[0]:.0f} s after {waited:.0f} s of waiting")
                yield from self.stand(body, WAIT_S)
                waited += WAIT_S
            sim.watch = lambda t, arm: None if arm else body.mark_at(t)
            reply = sim.navigate(req)
        finally:
            sim.nav, sim.watch = plain, None
        body.mark()
        yield
        return reply

    def act(self, body: Body, action: Callable[[], T]) -> Generator[None, None, T]:
        """Run one sim action where the robot stands, marking its track."""
        out = action()
        body.mark()
        yield
        return out

    def obstacles(self, name: str, at: float) -> Obstacles:
        """The map's obstacles plus the other robots' reserved regions and where they stand at sim time `at`."""
        env = scene(ENV).env
        bodies: list[Capsule | Patch] = [Capsule(f"robot {t.name}", t.position(at), t.position(at), MARGIN) for t in self.fleet.others(name)]
        bodies += [patch for n, r in self.reserved.items() if n != name for patch in region_patches(n, r, MARGIN)]
        return Obstacles([f.box() for f in env.furniture], env.cylinders, env.walls, bodies)

    def fetch(self, body: Body, task: Task) -> Step:
        """One fetch by one robot, as the coordinator runs it: scan for the object, ground its grasp region among
        the others, drive in, grasp (ground again on a failed grasp), tray, hand over in the user region."""
        sim, trial, name = body.sim, task.trial, task.trial.obj.name
        seen: Point3D | None = None
        assert sim.world is not None
        for pose in scan_poses(trial, sim.world.robot.base_pose()):
            try:
                yield from self.move(body, m.NavigateRequest(pose=pose))
                d = yield from self.act(body, lambda: sim.detect(m.DetectRequest(name)))
            except SimFailure:
                continue
            hit = next(x for x in d.detections if x.name == name)
            seen, others = Point3D(hit.x, hit.y, hit.z), [x for x in d.detections if x.name != name]
            break
        if seen is None:
            raise SimFailure("not_found", f"{name} not seen from any scan pose")
        clutter = clutter_boxes(trial, others)
        e = error_budget(trial, seen, bool(clutter))
        for attempt in range(1, MAX_GRASPS + 1):
            g = yield from self.ground(body, seen, e, clutter)
            goal = region_goal(g.region.polygon, Pose2D(g.pose.x, g.pose.y, g.pose.yaw), (seen.x, seen.y), self.profile.working_direction_deg)
            self.reserved[body.name] = g.region.polygon
            try:
                try:
                    yield from self.move(body, m.NavigateRequest(region=goal))
                except SimFailure as exc:  # a region too thin to enter: its exact pose p*, as the coordinator does
                    if exc.code != "bad_request":
                        raise
                    yield from self.move(body, m.NavigateRequest(pose=Pose2D(g.pose.x, g.pose.y, g.pose.yaw)))
                yield from self.act(body, lambda: sim.grasp(m.GraspRequest(name)))
                break
            except SimFailure:
                if attempt == MAX_GRASPS:
                    raise
        yield from self.act(body, sim.put_on_tray)
        yield from self.hand_over(body)
        yield from self.act(body, lambda: sim.deliver(m.DeliverRequest(USER)))
        self.reserved.pop(body.name, None)  # handed over: its spot by the user is free, as the live coordinator lets it go

    def ground(self, body: Body, seen: Point3D, e: float, clutter: list[Box]) -> Generator[None, None, GraspGrounding]:
        """Ground the grasp from where the robot finds itself among the others; when they leave no region, stand
        WAIT_S and ground again, up to PATIENCE_S."""
        waited = 0.0
        while True:
            robot = (yield from self.act(body, body.sim.localise)).pose
            try:
                return ground_grasp(seen, robot, self.obstacles(body.name, body.sim.sim_time), self.profile, e, clutter)
            except DomainError as exc:
                if waited >= PATIENCE_S:
                    raise SimFailure("unreachable", f"no grounding among the others after {waited:.0f} s: {exc}") from exc
            yield from self.stand(body, WAIT_S)
            waited += WAIT_S

    def stand(self, body: Body, seconds: float) -> Step:
        """Stand still for `seconds` of sim time, waiting for the others (counted)."""
        body.sim.wait(seconds)
        body.mark()
        self.waited_s += seconds
        yield

    def hand_over(self, body: Body) -> Step:
        """Drive into the user region, less the other robots' reserved regions and bodies, reserving the spot the
        drive ends on; when the others leave no room, stand and look again."""
        sim = body.sim
        waited = 0.0
        while True:
            room = shapely.Point(self.user).buffer(HAND_OVER_RADIUS)
            for n, r in self.reserved.items():
                if n != body.name:
                    room = room.difference(r.buffer(MARGIN))
            for t in self.fleet.others(body.name):
                room = room.difference(shapely.Point(t.position(sim.sim_time)).buffer(MARGIN))
            parts = [p for p in shapely.get_parts(room) if isinstance(p, shapely.Polygon) and p.area > 0.01]
            if parts:
                break
            if waited >= PATIENCE_S:
                raise SimFailure("unreachable", "the user region stays taken by other robots")
            yield from self.stand(body, WAIT_S)
            waited += WAIT_S
        part = max(parts, key=lambda p: p.area)
        goal = m.RegionGoal(Point2.of(part.exterior.coords[:-1]), face=self.user, working_direction_deg=0.0)
        self.reserved[body.name] = part
        yield from self.move(body, m.NavigateRequest(region=goal))
        assert sim.world is not None
        here = sim.world.robot.base_pose()
        self.reserved[body.name] = shapely.Point(here.x, here.y).buffer(0.01)

    def park(self, body: Body) -> Step:
        """Drive back to the robot's parking place (none of the others' business: no reservation)."""
        self.reserved.pop(body.name, None)  # a fetch that failed on the way still held its region
        yield from self.move(body, m.NavigateRequest(pose=self.parks[body.name]))

    # ---- the event loop -----------------------------------------------------------------------

    def run(self, tick: Tick = lambda: None) -> None:
        """Dispatch every task at its arrival and step the robot furthest behind in sim time, until all is done."""
        arrivals = deque(self.tasks)
        running: dict[str, tuple[Step, Task | None]] = {}
        while arrivals or running or any(self.queues.values()):
            busy = [n for n in self.fleet.bodies if n in running or self.queues[n]]
            clock = {n: self.fleet.bodies[n].sim.sim_time for n in busy}
            if arrivals and (not busy or arrivals[0].arrival <= min(clock.values())):
                self.dispatch(arrivals.popleft())
                continue
            name = min(busy, key=lambda n: clock[n])
            body = self.fleet.bodies[name]
            if name not in running:
                nxt = self.queues[name].popleft()
                if body.sim.sim_time < nxt.arrival:
                    body.sim.wait(nxt.arrival - body.sim.sim_time)
                    body.mark()
                running[name] = (self.fetch(body, nxt), nxt)
            step, task = running[name]
            try:
                next(step)
                continue
            except StopIteration:
                failure = None
            except SimFailure as exc:
                failure = exc.message
            del running[name]
            if task is not None:
                self._ended(body, task, failure)
                tick()
                if not self.queues[name]:
                    running[name] = (self.park(body), None)
            if not self.queues[name]:
                self.free_at[name] = body.sim.sim_time

    def _ended(self, body: Body, task: Task, failure: str | None) -> None:
        """Record a task's end and drop its reservation; a failed task's object leaves the world with the robot's load."""
        self.reserved.pop(body.name, None)
        if failure is None:
            self.done.append(Done(task, body.name, body.sim.sim_time))
        else:
            self.done.append(Done(task, body.name, None, failure))
            sim = body.sim
            if sim.holding is not None or sim.tray:  # what it could not hand over goes back to nobody: drop it
                assert sim.world is not None
                for obj in [*sim.tray, *([sim.holding] if sim.holding else [])]:
                    if obj in sim.world.objects:
                        sim.world.remove_object(obj)
                sim.holding, sim.grip, sim.tray = None, None, []

    def figures(self) -> dict:
        """Tasks done per simulated hour, time to deliver, failures, waiting, near misses and collisions."""
        delivered = [d for d in self.done if d.delivered is not None]
        to_deliver = [d.delivered - d.task.arrival for d in delivered if d.delivered is not None]
        end = max(b.sim.sim_time for b in self.fleet.bodies.values())
        last = max((d.delivered for d in delivered if d.delivered is not None), default=0.0)
        pairs = closest_approaches([b.track() for b in self.fleet.bodies.values()], 0.0, end)
        return {
            "robots": len(self.fleet.bodies),
            "tasks": len(self.done),
            "delivered": len(delivered),
            "failed": {f"{d.task.trial.obj.name} ({d.robot})": d.reason for d in self.done if d.delivered is None},
            "tasks_per_sim_hour": 3600.0 * len(delivered) / last if last else 0.0,
            "last_delivery_s": last,
            "mean_time_to_deliver_s": float(np.mean(to_deliver)) if to_deliver else None,
            "p90_time_to_deliver_s": float(np.percentile(to_deliver, 90)) if to_deliver else None,
            "tasks_per_robot": {n: sum(d.robot == n for d in self.done) for n in self.fleet.bodies},
            "waited_for_others_s": self.waited_s,
            "near_misses": sum(p[3] for p in pairs),
            "collisions": sum(p[4] for p in pairs),
            "closest_gap_m": min((p[2] for p in pairs), default=None),
        }


def run_fleet(tasks: Sequence[Task], robots: int, seed: int, tick: Tick = lambda: None) -> tuple[dict, list[Track]]:
    """The tasks served by `robots` robots in one world: its figures (and wall time) and the robots' tracks."""
    names = [f"r{k + 1}" for k in range(robots)]
    fleet = Fleet(names)
    try:
        t0 = time.perf_counter()
        park = scene(ENV).env.place(PARK)
        fleet.first.reset(m.ResetRequest(inline=Scenario("fleet-parking", ENV, Pose2D(park.x, park.y, park.yaw), [])))
        parks = parking(fleet, robots)
        truth = [t.trial.obj for t in tasks]
        fleet.reset(Scenario("fleet", ENV, parks[0], truth, seed=seed), parks)
        run = Run(fleet, parks, tasks)
        run.run(tick)
        return {**run.figures(), "wall_s": time.perf_counter() - t0}, [b.track() for b in fleet.bodies.values()]
    finally:
        fleet.close()


def bench_fleet(n_tasks: int = TASKS, seed: int = 0, counts: Sequence[int] = ROBOTS, tick: Tick = lambda: None,
                placed: Tick = lambda: None, picture: Path | None = None) -> dict:
    """The same tasks served by each fleet size, and the ratios of each to the single robot; with `picture`, the
    robots' tracks drawn there."""
    tasks = make_tasks(n_tasks, seed, placed)
    out: dict = {"env": ENV, "tasks": n_tasks, "seed": seed, "mean_arrival_gap_s": MEAN_GAP_S,
                 "last_arrival_s": max(t.arrival for t in tasks), "near_miss_m": NEAR_MISS, "clearance_m": CLEARANCE, "fleets": {}}
    runs = {str(n): run_fleet(tasks, n, seed, tick) for n in counts}
    out["fleets"] = {n: figures for n, (figures, _) in runs.items()}
    base = out["fleets"][str(counts[0])]
    for n in counts[1:]:
        f = out["fleets"][str(n)]
        out[f"throughput_{n}_vs_{counts[0]}"] = f["tasks_per_sim_hour"] / base["tasks_per_sim_hour"] if base["tasks_per_sim_hour"] else None
        if f["mean_time_to_deliver_s"] and base["mean_time_to_deliver_s"]:
            out[f"time_to_deliver_{n}_vs_{counts[0]}"] = f["mean_time_to_deliver_s"] / base["mean_time_to_deliver_s"]
    out["collisions"] = sum(f["collisions"] for f in out["fleets"].values())
    out["near_misses"] = sum(f["near_misses"] for f in out["fleets"].values())
    if picture is not None:
        from harness.fleet_picture import draw_fleets

        user = scene(ENV).env.place(USER)
        out["picture"] = str(draw_fleets(ENV, runs, [(t.trial.obj.x, t.trial.obj.y) for t in tasks], (user.x, user.y), picture))
    return out
