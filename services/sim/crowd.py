"""Driving among walking people: the base follows its path in steps of DT sim seconds and goes on only while
that keeps CLEARANCE (edge to edge) from every person; otherwise it stands, or backs along its path when a
person comes towards it. Held up for REPLAN_S it plans again around the people where they stand (navigation's
discs), so a person who stopped in a corridor or in part of a goal region is driven round; it gives up after
`patience` seconds without progress (a person standing in the only way or region), or after WAIT_ROUNDS times
that in waits all told (people who keep it dancing round them); held up by someone who waits
for it (the base stands in their way) it gives way instead: drives to the nearest spot clear of where they are about
to walk, waits there and then plans its way on; held up by a walker with the right of way (another robot of a shared
world whose drive was committed first) with no way round, it makes way: drives to the nearest spot off that robot's
way ahead and plans its way on from there once it has passed. People walk their routes;
they only stop, and walk on later, where one more step would bring them within PERSONAL_GAP of the base (people
pass a robot closer than it keeps from them, but do not walk into it), so their walks come out delayed; after
TURN_BACK_S standing for the base they turn back the way they came (a robot working where they wanted to go). Other
robots of a shared world are walkers too, as their timed plans or where they stand, but never held up by the base (they
yield by their own drives); a drive may stand at its start first (`wait`), to let a robot with the right of way by. Turning
or aligning on the spot brings the base nearer to nobody, so it goes on whoever is about. The unpaced and the paced drive step the same way.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace

import shapely
from shapely.geometry.base import BaseGeometry

from services.sim.human import HumanWalk
from services.sim.navigation import Disc, NavMap, Path
from services.sim.timing import TimeModel
from shared.geometry import Pose2D, wrap_deg

DT = 0.1
CLEARANCE = 0.5
PATIENCE_S = 20.0
LOOKAHEAD_S = 3.0
"""The base steps on only to where it could stand this long without a person coming within CLEARANCE."""
LOOK_STEP = 0.25
PERSONAL_GAP = 0.1
TURN_BACK_S = 8.0
"""A person who has stood this long for a robot in their way turns back the way they came."""
REPLAN_S = 2.0
WAIT_ROUNDS = 3
GIVE_WAY_S = 6.0
"""Giving way, the base keeps clear of where a waiting person will walk over this many seconds."""
"""Held up this long, the base plans a new way around the people where they stand (and again as often)."""

PLAN_STEP_S = 0.5
"""Sim seconds between two points of the timed plan a drive shows the other robots of a shared world."""
Moments = list[tuple[float, tuple[float, float]]]
"""Where a base is at given sim times, ascending."""

Replan = Callable[[Pose2D, Sequence[Disc]], tuple[Path, Pose2D] | None]
"""A new path and goal pose from where the base stands around the discs, or None if they leave none."""


def gap(xy: tuple[float, float], walks: Sequence[HumanWalk], t: float, base_radius: float) -> tuple[float, str]:
    """The smallest edge-to-edge distance from a base at xy to a person at sim time t, and who (inf if nobody)."""
    best, who = math.inf, ""
    for w in walks:
        d = math.dist(xy, w.position(t)) - w.radius - base_radius
        if d < best:
            best, who = d, w.name
    return best, who


def moments(path: Path, turn: float, exact: bool, time: TimeModel, t0: float, step: float, wait: float = 0.0) -> Moments:
    """Where a base driving `path` (turning `turn` degrees, aligning at the end if `exact`) from sim time t0 is, every
    `step` sim seconds and at its end, standing at the start for `wait` seconds first."""
    duration = time.travel(path.length, turn, exact)
    n = max(1, math.ceil(duration / step))
    out = [(t0 + k * step, path.points[0]) for k in range(math.ceil(wait / step - 1e-9))]
    return out + [(t0 + wait + e, path.prefix(time.progress(e, path.length, turn)).points[-1]) for e in (min(duration, k * step) for k in range(n + 1))]


def conflict(timed: Moments, tracks: Sequence[HumanWalk], keep: float, base_radius: float) -> tuple[float, str] | None:
    """The first moment (sim time, whose track) at which a base at the timed positions comes within `keep` (edge to
    edge) of one of `tracks` at the same time, nearer than at the first moment (drawing away from a robot already too
    near is no conflict); None if it keeps clear throughout."""
    t0, xy0 = timed[0]
    for track in tracks:
        first = gap(xy0, [track], t0, base_radius)[0]
        for t, xy in timed:
            d = gap(xy, [track], t, base_radius)[0]
            if d < keep and d < first - 1e-6:
                return t, track.name
    return None


def discs(walks: Sequence[HumanWalk], t: float) -> list[Disc]:
    """The people where they are at sim time t, as discs the base keeps CLEARANCE from."""
    return [Disc(w.name, *w.position(t), w.radius, CLEARANCE) for w in walks]


def step_people(walks: list[HumanWalk], xy: tuple[float, float], t: float, base_radius: float) -> set[str]:
    """Let each person take their step from sim time t to t + DT unless it brings them within PERSONAL_GAP of a base
    at xy: then they stand (their walk starts DT later), and after TURN_BACK_S of that they turn back. Returns who
    stood for the base."""
    held = set()
    for k, w in enumerate(walks):
        there = w.position(t + DT)
        if math.dist(there, xy) - w.radius - base_radius < PERSONAL_GAP and math.dist(there, xy) < math.dist(w.position(t), xy):
            w = replace(w, start_time=w.start_time + DT, held_s=w.held_s + DT)
            walks[k] = w.turned_back(t + DT) if w.held_s >= TURN_BACK_S else w
            held.add(w.name)
        elif w.held_s:
            walks[k] = replace(w, held_s=0.0)
    return held


def stand_among(walks: Sequence[HumanWalk], xy: tuple[float, float], start: float, duration: float, base_radius: float) -> tuple[tuple[HumanWalk, ...], float]:
    """The people's walks after the base stood at xy for `duration` sim seconds from `start`, and the smallest gap
    to a person meanwhile."""
    out = list(walks)
    t, closest = start, gap(xy, out, start, base_radius)[0]
    while t < start + duration:
        step_people(out, xy, t, base_radius)
        t += DT
        closest = min(closest, gap(xy, out, t, base_radius)[0])
    return tuple(out), closest


class CrowdDrive:
    """One move among people, stepped DT sim seconds at a time from sim time `t0`: its legs (the planned path, then
    each new way round the people), where the base is, the seconds it waited, who blocked it for good and the
    smallest gap to a person. `people` is the walks list, delayed in place as people stand aside."""

    def __init__(self, path: Path, goal: Pose2D, start: Pose2D, exact: bool, time: TimeModel, t0: float, people: list[HumanWalk],
                 nav: NavMap, replan: Replan, patience: float = PATIENCE_S, watch: BaseGeometry | None = None,
                 robots: frozenset[str] = frozenset(), wait: float = 0.0) -> None:
        """`watch`: the goal (its region, or its pose as a point) to end the move at as soon as a person comes within
        CLEARANCE of it or of the way ahead who was not there when it started (`entered_by` says who). `robots`: the
        names of the walkers that are other robots of a shared world: kept clear of and driven round as people are,
        but never a person who enters, and their gaps kept apart (`closest_robot`). `wait`: sim seconds to stand
        before setting out (to let another robot's planned track by)."""
        self.time, self.exact, self.nav, self.replan, self.patience = time, exact, nav, replan, patience
        self.watch, self.entered_by, self.robots = watch, "", robots
        self.base_radius = nav.radius
        self.people, self.held, self.aside = people, set[str](), False
        self.closer_moves, self.closer_robot_moves = 0, 0
        """Steps where the base's own move left it nearer than CLEARANCE to a person (to another robot) and nearer to
        them than standing would have (navigation's promise is that there are none); each counts its own walkers."""
        self.t, self.waited, self.stuck, self.since_round, self.blocked_by = t0, 0.0, 0.0, 0.0, ""
        self.sets_out = t0 + wait
        self.driven: list[tuple[float, float]] = [path.points[0]]
        self._leg(path, goal, start, 0.0)
        self.closest, self.closest_robot = math.inf, math.inf
        """The smallest gaps to a person and to another robot so far."""
        self._note_gaps()
        self.present = self._in_the_way()
        """Who was in the goal or the way when the move started (planned round already), while they stay there."""

    def _apart(self) -> tuple[list[HumanWalk], list[HumanWalk]]:
        """The walkers that are people, and those that are other robots."""
        return [w for w in self.people if w.name not in self.robots], [w for w in self.people if w.name in self.robots]

    def _note_gaps(self) -> None:
        """Keep the smallest gaps from the base now to a person and to another robot."""
        people, robots = self._apart()
        self.closest = min(self.closest, gap(self.xy(), people, self.t, self.base_radius)[0])
        self.closest_robot = min(self.closest_robot, gap(self.xy(), robots, self.t, self.base_radius)[0])

    def _in_the_way(self) -> set[str]:
        """Who is now within CLEARANCE (edge to edge with the base) of the watched goal or of the way ahead."""
        if self.watch is None:
            return set()
        ahead = self.way_ahead()
        area = shapely.union(self.watch, shapely.LineString(ahead)) if len(ahead) > 1 else self.watch
        reach = CLEARANCE + self.base_radius
        return {w.name for w in self.people if w.name not in self.robots and area.distance(shapely.Point(w.position(self.t))) - w.radius < reach}

    def plan(self, step: float = PLAN_STEP_S) -> tuple[list[float], list[tuple[float, float]]]:
        """Where the base will be from now if nothing holds it up (sim times, points): standing until it sets out, then
        along the rest of its leg, every `step` seconds; what another robot of a shared world yields to."""
        t = max(self.t, self.sets_out)
        times, points = ([self.t], [self.xy()]) if t > self.t else ([], [])
        n = max(1, math.ceil((self.duration - self.elapsed) / step))
        for k in range(n + 1):
            e = min(self.duration, self.elapsed + k * step)
            times.append(t + e - self.elapsed)
            points.append(self._at(e))
        return times, points

    def way_ahead(self) -> list[tuple[float, float]]:
        """The rest of the path the base is on, from where it is."""
        done = self.path.prefix(self._progress(self.elapsed)).points
        return [done[-1], *self.path.points[len(done) - 1:]]

    def _leg(self, path: Path, goal: Pose2D, start: Pose2D, elapsed: float, aside: bool = False) -> None:
        """Set out on a path to a goal from a pose, `elapsed` seconds into the move already (no second start-up);
        `aside`: only out of someone's way (no final alignment, the move goes on from there)."""
        self.path, self.start, self.aside = path, start, aside
        if not aside:
            self.goal = goal
        self.turn = wrap_deg(goal.yaw - start.yaw)
        self.duration = max(elapsed, self.time.travel(path.length, self.turn, self.exact and not aside))
        self.elapsed = self.furthest = elapsed

    def _progress(self, elapsed: float) -> float:
        """The fraction of this leg done `elapsed` seconds into it."""
        return self.time.progress(elapsed, self.path.length, self.turn)

    def _at(self, elapsed: float) -> tuple[float, float]:
        """Where the base is `elapsed` seconds into this leg."""
        return self.path.prefix(self._progress(elapsed)).points[-1]

    def xy(self) -> tuple[float, float]:
        """Where the base is now."""
        return self._at(self.elapsed)

    def pose(self) -> Pose2D:
        """The base's pose now (heading turned as far as the leg has come)."""
        x, y = self.xy()
        return Pose2D(x, y, wrap_deg(self.start.yaw + self._progress(self.elapsed) * self.turn))

    def closest_now(self) -> float:
        """The gap from the base to the nearest person now."""
        return gap(self.xy(), self.people, self.t, self.base_radius)[0]

    def trail(self) -> list[tuple[float, float]]:
        """The polyline driven so far, over every leg."""
        return self.driven + self.path.prefix(self._progress(self.elapsed)).points[1:]

    @property
    def arrived(self) -> bool:
        """Whether the move is over at its goal."""
        return self.elapsed >= self.duration and not self.blocked_by and not self.entered_by and not self.aside

    def _soon(self, xy: tuple[float, float], now: float) -> float:
        """The smallest gap a base standing at xy would have over the next LOOKAHEAD_S seconds."""
        return min(gap(xy, self.people, now + k * LOOK_STEP, self.base_radius)[0] for k in range(int(LOOKAHEAD_S / LOOK_STEP) + 1))

    def _round(self) -> bool:
        """Plan a new leg around the people where they stand now; whether there is one."""
        found = self.replan(self.pose(), discs(self.people, self.t))
        if found is None:
            return False
        path, goal = found
        self.driven = self.trail()
        self._leg(path, goal, self.pose(), min(self.elapsed, self.time.startup_s))
        return True

    def _give_way(self) -> bool:
        """Drive out of the way of the people waiting for the base: to the nearest spot clear of where they will
        walk over GIVE_WAY_S; whether there is one."""
        waiting = [w for w in self.people if w.name in self.held]
        keep = [(*w.position(self.t + k * LOOK_STEP), w.radius + self.base_radius + CLEARANCE)
                for w in waiting for k in range(int(GIVE_WAY_S / LOOK_STEP) + 1)]
        return self._aside([w for w in self.people if w.name not in self.held], keep)

    def _aside(self, others: Sequence[HumanWalk], keep: Sequence[tuple[float, float, float]]) -> bool:
        """Set out for the nearest spot clear of every point (x, y, r) of `keep`, round `others` where they stand
        (the move goes on from there); whether there is one."""
        path = self.nav.avoiding(discs(others, self.t)).away_from(self.xy(), keep)
        if path is None:
            return False
        here = self.pose()
        self.driven = self.trail()
        self._leg(path, Pose2D(*path.points[-1], here.yaw), here, min(self.elapsed, self.time.startup_s), aside=True)
        return True

    def _make_way(self) -> bool:
        """Held up by a walker with the right of way (another robot whose drive was committed first) and no way round
        it: drive to the nearest spot CLEARANCE off its way ahead and wait there; whether there is one."""
        first = next((w for w in self.people if w.name == gap(self.xy(), self.people, self.t, self.base_radius)[1]), None)
        if first is None or not first.right_of_way:
            return False
        reach = first.radius + self.base_radius + CLEARANCE
        return self._aside([w for w in self.people if w is not first], [(x, y, reach) for x, y in Path(list(first.right_of_way)).samples(LOOK_STEP)])

    def _may_go(self, there: tuple[float, float]) -> bool:
        """Whether the base may step on to `there`: it keeps CLEARANCE over the look-ahead, or (within someone's
        clearance already, leaving it) it comes no nearer to anyone now and has no worse a look-ahead than here."""
        soon = self._soon(there, self.t + DT)
        if soon >= CLEARANCE:
            return True
        here = self.xy()
        now = gap(there, self.people, self.t + DT, self.base_radius)[0]
        return now >= min(CLEARANCE, gap(here, self.people, self.t, self.base_radius)[0]) and soon >= self._soon(here, self.t + DT)

    def _nearer(self, walks: Sequence[HumanWalk], there: tuple[float, float], here: tuple[float, float]) -> bool:
        """Whether stepping from here to there over the next DT leaves the base within CLEARANCE of one of `walks`
        and nearer to them than standing would."""
        moved, stood = (gap(xy, walks, self.t + DT, self.base_radius)[0] for xy in (there, here))
        return moved < min(CLEARANCE, stood) - 1e-9

    def _step_people(self, there: tuple[float, float]) -> None:
        """The people's step as the base goes to `there` (the other robots' tracks are theirs, not held up by it)."""
        people, robots = self._apart()
        self.held = step_people(people, there, self.t, self.base_radius)
        self.people[:] = [*people, *robots]

    def step(self) -> bool:
        """Drive DT seconds on (or stand, or back off); False once the move is over: arrived, blocked or (watching)
        someone entered the goal or the way."""
        if self.arrived or self.blocked_by or self.entered_by:
            return False
        if self.t < self.sets_out - 1e-9:  # standing to let another robot by first
            self._step_people(self.xy())
            self.t += DT
            self._note_gaps()
            return True
        ahead = min(self.duration, self.elapsed + DT)
        step = ahead
        if self._at(ahead) != self.xy() and not self._may_go(self._at(ahead)):  # stand, back off or (a person coming from behind) go on, whichever keeps furthest
            moves = (self.elapsed, max(0.0, self.elapsed - DT), ahead)
            step = max(moves, key=lambda e: (gap(self._at(e), self.people, self.t + DT, self.base_radius)[0], e == self.elapsed))
        if step > self.furthest:
            self.furthest, self.stuck, self.since_round = step, 0.0, 0.0
        else:
            self.waited, self.stuck, self.since_round = self.waited + DT, self.stuck + DT, self.since_round + DT
            if self.stuck > self.patience or self.waited > WAIT_ROUNDS * self.patience:
                self.blocked_by = gap(self.xy(), self.people, self.t, self.base_radius)[1]
                return False
            if self.since_round >= REPLAN_S - 1e-9:
                self.since_round = 0.0
                if self._give_way() if self.held else self._round() or self._make_way():
                    step = self.elapsed
        here, there = self.xy(), self._at(step)
        self._step_people(there)
        if there != here:
            people, robots = self._apart()
            self.closer_moves += self._nearer(people, there, here)
            self.closer_robot_moves += self._nearer(robots, there, here)
        self.elapsed, self.t = step, self.t + DT
        self._note_gaps()
        if self.watch is not None and not self.arrived:
            there_now = self._in_the_way()
            self.entered_by = min(there_now - self.present, default="")
            self.present &= there_now
            if self.entered_by:
                return False
        return not self.arrived
