"""Several robots in one simulated world: one PyBullet world and one truth, a body and a Simulation per robot (its
own clock, noise, gripper and tray), and each robot's track over sim time, so the others can treat it as a
moving obstacle. Tracks are walkers (human.py's interface): whatever keeps the base clear of people (crowd.gap)
keeps it clear of another robot. Beyond the last moment a robot has simulated, it stands where it is.

A move is committed in the order of the robots' clocks (the fleet's caller steps the robot that is furthest
behind), so every track a move is checked against is known up to at least the move's start: a move that would
come within CLEARANCE of another robot waits (yields to the moves committed before it), and a robot standing
still in the way is driven round (`clear_move`; `around`: the map with the standing robots as round obstacles).

Live (the sim service serving several robots, `srs up --robots r1,r2`), the robots' calls come when their
coordinators make them, not in the order of their clocks; the world has one clock (timeline.py): a robot idle
meanwhile joins the world's now at its next call, and drives are stepped in clock order, the world's lock held per
step, so the others' calls are served while an unpaced drive is under way and every step meets the others as they
are at its moment. A drive committed before another's has the right of way: the later one knows its timed plan
(`fellows`), plans its first way round the footprints of the robots standing still and either waits at its start
until that plan keeps clear of it or goes round its way ahead, whichever arrives first (`way_among`, with the
same timed check, crowd.conflict, as `clear_move`), yields to where it will be as it drives (crowd.py's look-ahead)
and, held up by it with no way round (two head-on in a passage too narrow to pass), gets off its way and lets it
by; the robots without the right of way are walkers standing where their bodies are now. A robot's
`reset` (`reset_one`) loads the world for every robot only when the map changes; on the same map the objects go
back where the scenario puts them (but those another robot holds or carries) and only that robot starts afresh.
People are the world's: every robot senses and drives among the same ones (human.People, timed on the logs'
timeline, each robot seeing them at its own clock), whichever robot's call started them; a reset puts them back
as the scenario has them, for every robot.
"""

from __future__ import annotations

import bisect
import functools
import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

import msgspec

from services.sim.crowd import CLEARANCE as WALKER_CLEARANCE
from services.sim.crowd import Moments, conflict, moments
from services.sim.errors import SimFailure
from services.sim.human import HumanWalk
from services.sim.navigation import Disc, NavMap, Path
from services.sim.robot import BASE_RADIUS, Robot
from services.sim.simulation import Simulation, checked_scenario
from services.sim.timeline import Timeline
from services.sim.world import World
from shared.environment import Scenario
from shared.fleet_margin import ROBOT_CLEARANCE as CLEARANCE
from shared.geometry import Pose2D, wrap_deg
from shared.messages import sim as m

NEAR_MISS = 0.3
"""Closer than this (edge to edge) two robots have a near miss; below 0 they collide."""
CHECK_STEP_S = 0.1
"""Sim seconds between two moments of a planned move checked against the other robots' tracks."""
WAIT_STEP_S = 1.0
"""Sim seconds between two waits tried before a live drive sets out to let another robot's planned track by."""
WAY_SAMPLE_M = 0.25
"""Metres between two points of a moving robot's way ahead that a live drive may plan round."""
KEPT_MAPS = 64
START_GAP = WALKER_CLEARANCE + 0.25
"""How far apart (edge to edge) robots start in a live world: outside each other's clearance as walkers."""
START_WITHIN = 3.0
"""How far from the scenario's start pose a robot of a live world may start (m)."""
START_GRID = 0.25


@dataclass(frozen=True)
class Track(HumanWalk):
    """A robot's positions over sim time: `path[k]` at `times[k]` (ascending), straight between them; it stands at
    the first before `times[0]` and at the last after the end (what has not been simulated yet)."""

    times: tuple[float, ...] = ()

    def position(self, t: float) -> tuple[float, float]:
        """Where the robot is at sim time t (shifted by start_time - times[0], as a walk is delayed)."""
        if not self.times:
            return self.path[-1]
        t -= self.start_time - self.times[0]
        k = bisect.bisect_right(self.times, t)
        if k == 0:
            return self.path[0]
        if k == len(self.times):
            return self.path[-1]
        (t0, a), (t1, b) = (self.times[k - 1], self.path[k - 1]), (self.times[k], self.path[k])
        f = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
        return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))

    @property
    def end_time(self) -> float:
        """The last moment simulated."""
        return self.start_time + (self.times[-1] - self.times[0] if self.times else 0.0)


@dataclass
class Body:
    """One robot of the fleet: its name, its Simulation (on the shared world) and its track so far."""

    name: str
    sim: Simulation
    times: list[float] = field(default_factory=list)
    points: list[tuple[float, float]] = field(default_factory=list)

    def mark(self) -> None:
        """Add where the base is now, at the robot's clock, to its track."""
        self.mark_at(self.sim.sim_time)

    def mark_at(self, t: float) -> None:
        """Add where the base is now to its track at sim time t (a later mark at the same time replaces it)."""
        assert self.sim.world is not None
        pose = self.sim.world.robot.base_pose()
        if self.times and self.times[-1] >= t:
            self.times.pop()
            self.points.pop()
        self.times.append(t)
        self.points.append((pose.x, pose.y))

    def track(self) -> Track:
        """The track so far, as a walker."""
        return Track(tuple(self.points), 1.0, self.times[0], BASE_RADIUS, name=self.name, times=tuple(self.times))


class BodyView:
    """The shared world as one robot's Simulation sees it: everything of the world, with `robot` its own body."""

    def __init__(self, world: World, robot: Robot) -> None:
        self.world = world
        self.robot = robot

    def __getattr__(self, name: str) -> object:
        return getattr(self.world, name)

    def close(self) -> None:
        """The world is the fleet's to close, not one robot's."""


class Fleet:
    """Robots `names` in one world: `reset` loads a scenario with every robot at its own start pose."""

    def __init__(self, names: Sequence[str], gui: bool = False, pace: float = 0.0) -> None:
        if not names or len(set(names)) != len(names):
            raise ValueError(f"a fleet needs distinct robot names, got {list(names)}")
        first = Simulation(gui=gui, pace=pace)
        self.bodies = {n: Body(n, first if k == 0 else Simulation(pace=pace)) for k, n in enumerate(names)}
        self.first = first
        self.timeline = Timeline([b.sim for b in self.bodies.values()])
        """The world's one clock, which a live robot's calls join and its drives step by (`live`)."""
        for body in self.bodies.values():
            body.sim.lock = first.lock  # one world, one lock, from the start
            body.sim.world_people = first.world_people  # and one set of people, whichever robot's call started them
        self.resetting = threading.Lock()
        """Held through a live robot's reset: two robots' first resets must not both load the world."""
        self._maps: dict[tuple[float, tuple[tuple[float, float], ...]], NavMap] = {}
        self.loaded = False
        self.closest = math.inf
        """The smallest gap (edge to edge) between two bodies seen since the world was loaded (`observe`)."""

    def reset(self, scenario: Scenario, starts: Sequence[Pose2D]) -> None:
        """Load `scenario` (its robot pose is the first robot's) and start every other robot at its pose."""
        if len(starts) != len(self.bodies):
            raise ValueError(f"{len(self.bodies)} robots need as many start poses, got {len(starts)}")
        self.first.reset(m.ResetRequest(inline=scenario))
        world = self.first.world
        assert world is not None and self.first.nav is not None
        epoch = max([self.first.epoch_ns, *(b.sim.clock_ns() + 1_000_000 for b in self.bodies.values() if b.sim is not self.first)])
        self.first.epoch_ns = epoch  # every robot's clock starts at once: one timeline for the world
        for k, (body, start) in enumerate(zip(self.bodies.values(), starts, strict=True)):
            sim = body.sim
            if sim is not self.first:
                view = sim.world if isinstance(sim.world, BodyView) and sim.world.world is world else None
                if view is None:
                    view = BodyView(world, world.add_robot(f"robot {body.name}"))
                sim.world, sim.nav, sim.lock = view, self.first.nav, self.first.lock  # type: ignore[assignment]
                sim.begin(scenario, self.first.truth, start, scenario.seed + k, epoch)
            else:
                world.robot.set_base(start)
            hit = self.first.nav.blocker(start.x, start.y)
            if hit is not None:
                raise ValueError(f"robot {body.name} starts at ({start.x:.2f}, {start.y:.2f}) on {hit}")
            body.times, body.points = [], []
            body.mark()
        self._maps.clear()
        self.loaded, self.closest = True, math.inf
        self.observe()

    def others(self, name: str) -> list[Track]:
        """Every other robot's track."""
        return [b.track() for n, b in self.bodies.items() if n != name]

    def standing(self, name: str, t0: float, t1: float) -> list[tuple[float, float]]:
        """Where the other robots stand still from sim time t0 to t1 (by their tracks; beyond them they stand)."""
        out = []
        for track in self.others(name):
            here = track.position(t0)
            if track.end_time <= t0 or all(math.dist(here, track.position(t)) < 1e-3 for t in (t1, *track.times) if t0 <= t <= t1):
                out.append(here)
        return out

    def around(self, spots: list[tuple[float, float]], keep: float = CLEARANCE) -> NavMap:
        """The navigation map with robots standing at `spots` as discs of their base radius the base keeps `keep` from
        (navigation's own `avoiding`, as for people standing in the way)."""
        at = tuple(sorted((round(x, 2), round(y, 2)) for x, y in spots))
        key = (keep, at)
        if key not in self._maps:
            if len(self._maps) >= KEPT_MAPS:
                self._maps.pop(next(iter(self._maps)))
            assert self.first.nav is not None
            self._maps[key] = self.first.nav.avoiding([Disc(f"robot at ({x:.2f}, {y:.2f})", x, y, BASE_RADIUS, keep) for x, y in at])
        return self._maps[key]

    def conflict(self, name: str, timed: Moments) -> tuple[float, str] | None:
        """The first moment (sim time, other robot) at which robot `name` at the given timed positions would come
        within CLEARANCE of another robot's track (crowd.conflict); None if it keeps clear throughout."""
        return conflict(timed, self.others(name), CLEARANCE, BASE_RADIUS)

    def clear_move(self, name: str, req: m.NavigateRequest) -> tuple[float, str] | None:
        """Make robot `name`'s move `req` keep clear of the others' tracks, committed in the order of the clocks: on
        the map if that keeps clear, else round the robots standing still over it (its map set to that); the
        first conflict left (sim time, robot or why there is no way), None if clear."""
        sim = self.bodies[name].sim
        timed = sim.planned(req, CHECK_STEP_S)
        hit = self.conflict(name, timed)
        if hit is None:
            return None
        sim.nav = self.around(self.standing(name, timed[0][0], timed[-1][0]))
        try:
            return self.conflict(name, sim.planned(req, CHECK_STEP_S))
        except SimFailure as exc:  # the robots standing there leave no way (yet)
            return timed[0][0], exc.message

    def close(self) -> None:
        """Disconnect the shared world."""
        self.first.close()

    # ---- a live shared world -----------------------------------------------------------------

    def live(self, name: str) -> None:
        """Make robot `name`'s navigation keep clear of the others where their bodies are now, let it neither detect
        nor grasp what they hold or carry, and note the gaps between the bodies at every moment of its drives
        (wrapping the watcher it has now)."""
        sim = self.bodies[name].sim
        sim.timeline = self.timeline
        sim.fellows = functools.partial(self.fellows, name)
        sim.way_among = functools.partial(self.way_among, name)
        sim.carried_by_others = functools.partial(self.carried, name)
        shown = sim.watch

        def watch(t: float, arm: bool) -> None:
            self.observe()
            if shown is not None:
                shown(t, arm)

        sim.watch = watch

    def poses(self) -> dict[str, Pose2D]:
        """Where every robot's body is now (none before the world is loaded)."""
        if not self.loaded:
            return {}
        return {n: pose for n, b in self.bodies.items() if (pose := b.sim.base_pose()) is not None}

    def fellows(self, name: str) -> list[HumanWalk]:
        """The other robots as robot `name` drives among them (called under the world's lock, as its drive steps): one
        whose drive was committed before `name`'s (or is under way while `name` is about to commit one) has the right of
        way, and comes as its timed plan on `name`'s clock, so `name` yields to where it will be, and, held up by it
        with no way round, gets off its way ahead; the others stand where their bodies are now."""
        me = self.bodies[name].sim
        mine = me.drive
        out: list[HumanWalk] = []
        for n, body in self.bodies.items():
            pose = body.sim.base_pose()
            if n == name or pose is None:
                continue
            drive = body.sim.drive
            if drive is not None and (mine is None or (drive[0], n) < (mine[0], name)):
                times, points = drive[1].plan()
                shift = (body.sim.epoch_ns - me.epoch_ns) / 1e9  # its clock on the world's timeline, read on name's
                out.append(Track(tuple(points), 1.0, times[0] + shift, BASE_RADIUS, name=f"robot {n}",
                                 right_of_way=tuple(drive[1].way_ahead()), times=tuple(t + shift for t in times)))
            else:
                out.append(Track(((pose.x, pose.y),), 1.0, 0.0, BASE_RADIUS, name=f"robot {n}"))
        return out

    def way_among(self, name: str, req: m.NavigateRequest, start: Pose2D) -> tuple[Path, Pose2D, float]:
        """Robot `name`'s first way for `req` from `start` among the others (under the world's lock): round the
        footprints of those standing still (their base radius plus the clearance its drive keeps from walkers,
        crowd.CLEARANCE, more than the fleet's ROBOT_CLEARANCE), or on the map where they
        leave none (the drive then waits for them, or fails naming one); against the timed plans of those under way
        (`fellows`), whichever arrives first of setting out once their tracks keep clear of it and going round their
        ways ahead; neither keeping clear, it sets out and yields as it goes."""
        sim = self.bodies[name].sim
        fellows = self.fellows(name)
        moving = [w for w in fellows if w.right_of_way]
        still = [w.position(sim.sim_time) for w in fellows if not w.right_of_way]
        try:
            path, goal = sim.route(req, start, self.around(still, WALKER_CLEARANCE))
        except SimFailure:
            path, goal = sim.route(req, start)
        if not moving:
            return path, goal, 0.0
        exact = req.pose is not None
        options = []
        last = max(w.end_time for w in moving)
        for k in range(max(1, math.ceil((last - sim.sim_time) / WAIT_STEP_S) + 1)):
            timed = moments(path, wrap_deg(goal.yaw - start.yaw), exact, sim.time, sim.sim_time, CHECK_STEP_S, k * WAIT_STEP_S)
            if conflict(timed, moving, WALKER_CLEARANCE, BASE_RADIUS) is None:
                options.append((timed[-1][0], path, goal, k * WAIT_STEP_S))
                break
        ahead = [(x, y) for w in moving for x, y in Path(list(w.right_of_way)).samples(WAY_SAMPLE_M)]
        try:
            round_path, round_goal = sim.route(req, start, self.first.nav.avoiding(  # type: ignore[union-attr]
                [Disc(f"robot at ({x:.2f}, {y:.2f})", x, y, BASE_RADIUS, WALKER_CLEARANCE) for x, y in [*still, *ahead]]))
            timed = moments(round_path, wrap_deg(round_goal.yaw - start.yaw), exact, sim.time, sim.sim_time, CHECK_STEP_S)
            if conflict(timed, moving, WALKER_CLEARANCE, BASE_RADIUS) is None:
                options.append((timed[-1][0], round_path, round_goal, 0.0))
        except SimFailure:
            pass  # their ways ahead leave no way round
        if not options:
            return path, goal, 0.0
        _, path, goal, wait = min(options, key=lambda o: o[0])
        return path, goal, wait

    def carried(self, name: str) -> dict[str, str]:
        """What the robots other than `name` hold or carry on their trays, and which robot."""
        return {o: n for n, b in self.bodies.items() if n != name for o in (*b.sim.tray, *([b.sim.holding] if b.sim.holding else []))}

    def observe(self) -> None:
        """Note the smallest gap between two robots' bodies now."""
        spots = list(self.poses().values())
        for k, a in enumerate(spots):
            for b in spots[k + 1:]:
                self.closest = min(self.closest, math.dist((a.x, a.y), (b.x, b.y)) - 2 * BASE_RADIUS)

    def spot(self, near: Pose2D, taken: Sequence[Pose2D]) -> Pose2D:
        """Where a robot starts near `near`: the nearest point of a START_GRID grid within START_WITHIN, clear of the
        map and START_GAP (edge to edge) from every pose in `taken`, that a drive from `near` reaches at most 1 m
        longer than straight (not behind a wall)."""
        nav = self.first.nav
        assert nav is not None
        n = int(START_WITHIN / START_GRID)
        offsets = sorted(((i * START_GRID, j * START_GRID) for i in range(-n, n + 1) for j in range(-n, n + 1)), key=lambda c: math.hypot(*c))
        for dx, dy in offsets:
            x, y = near.x + dx, near.y + dy
            if nav.blocker(x, y) is not None or any(math.dist((x, y), (t.x, t.y)) - 2 * BASE_RADIUS < START_GAP for t in taken):
                continue
            if dx or dy:
                try:
                    if nav.to_pose((near.x, near.y), (x, y)).length > math.hypot(dx, dy) + 1.0:
                        continue
                except SimFailure:
                    continue
            return Pose2D(x, y, near.yaw)
        raise SimFailure("unavailable", f"no room for robot within {START_WITHIN:g} m of ({near.x:.2f}, {near.y:.2f}): the others stand there")

    def reset_one(self, name: str, req: m.ResetRequest) -> m.ResetReply:
        """Robot `name`'s reset in a live world: a new map (or the first reset) loads it for every robot, each at
        its own spot near the scenario's start; on the map loaded, the objects go back where the scenario puts
        them (but those the other robots hold or carry) and only this robot starts afresh, the others go on."""
        with self.resetting:
            return self._reset_one(name, req)

    def _reset_one(self, name: str, req: m.ResetRequest) -> m.ResetReply:
        scenario, env = checked_scenario(req)
        body = self.bodies[name]
        if not self.loaded or self.first.world is None or self.first.world.env != env:
            return self._load(name, req)
        body.sim.stop_flag.set()
        with body.sim.driving, self.first.lock:
            world = self.first.world
            carried = self.carried(name)
            for obj in list(world.objects):
                if obj not in carried:
                    world.remove_object(obj)
            truth = self.first.truth  # every robot's one dict
            kept = {o: truth[o] for o in carried}
            truth.clear()
            truth.update(kept)
            heights = {f.name: f.h for f in env.furniture}
            for placed in scenario.truth:
                if placed.name not in carried:
                    world.add_object(placed, heights[placed.parent] + placed.h / 2)
                    truth[placed.name] = placed
            start = self.spot(scenario.robot, [b.sim.world.robot.base_pose() for n, b in self.bodies.items() if n != name and b.sim.world])
            body.sim.begin(scenario, truth, start, scenario.seed + list(self.bodies).index(name), self.timeline.now_ns())  # at the world's now
            body.times, body.points = [], []
            body.mark()
            return m.ResetReply(scenario.name, env.name, start, [o.name for o in scenario.truth if o.name not in carried], 0.0, 0.0)

    def _load(self, name: str, req: m.ResetRequest) -> m.ResetReply:
        """Load the scenario's world for every robot (their drives stopped first): `name` nearest the start."""
        for b in self.bodies.values():
            b.sim.stop_flag.set()
        others = [b.sim.driving for b in self.bodies.values() if b.sim is not self.first]
        for lock in others:
            lock.acquire()
        try:
            self.loaded = False  # until every robot stands in the new world
            reply = self.first.reset(req)  # the world and the map, validated
            scenario = self.first.scenario
            assert scenario is not None
            starts: dict[str, Pose2D] = {}
            for n in sorted(self.bodies, key=lambda n: n != name):
                starts[n] = self.spot(scenario.robot, list(starts.values()))
            self.reset(scenario, [starts[n] for n in self.bodies])
        finally:
            for lock in others:
                lock.release()
        return msgspec.structs.replace(reply, robot=starts[name])


def closest_approaches(tracks: Sequence[Track], t0: float, t1: float, step: float = 0.1) -> list[tuple[str, str, float, int, int]]:
    """For each pair of robots: (a, b, the smallest edge-to-edge gap over [t0, t1], how many separate times it
    fell below NEAR_MISS (near misses), how many below 0 (collisions)), sampled every `step` sim seconds."""
    out = []
    n = max(1, math.ceil((t1 - t0) / step))
    for i, a in enumerate(tracks):
        for b in tracks[i + 1:]:
            least, misses, hits, near, touching = math.inf, 0, 0, False, False
            for k in range(n + 1):
                t = t0 + k * step
                d = math.dist(a.position(t), b.position(t)) - a.radius - b.radius
                least = min(least, d)
                misses += d < NEAR_MISS and not near
                hits += d < 0 and not touching
                near, touching = d < NEAR_MISS, d < 0
            out.append((a.name, b.name, least, misses, hits))
    return out
