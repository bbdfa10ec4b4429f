"""Driving among walking people: the base follows its path in steps of DT sim seconds and goes on only while
that keeps CLEARANCE (edge to edge) from every person; otherwise it stands, or backs along its path when a
person comes towards it, and gives up after PATIENCE_S of waiting (a person standing in the only way or
region). People walk their routes; they only stop, and walk on later, where one more step would bring them
within PERSONAL_GAP of the base (people do not walk into a robot), so their walks come out delayed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from services.sim.human import HumanWalk
from services.sim.navigation import Path
from services.sim.timing import TimeModel

DT = 0.1
CLEARANCE = 0.5
PATIENCE_S = 20.0
LOOKAHEAD_S = 3.0
"""The base steps on only to where it could stand this long without a person coming within CLEARANCE."""
LOOK_STEP = 0.25
PERSONAL_GAP = 0.1


@dataclass(frozen=True)
class Drive:
    """How a move among people went: the sim time it took, how far along it got (its elapsed move time), the
    seconds spent waiting, who blocked it for good (None if it arrived) and the smallest gap to a person."""

    duration_s: float
    elapsed_s: float
    waited_s: float
    blocked_by: str | None
    closest: float
    walks: tuple[HumanWalk, ...]
    """The people's walks afterwards: delayed by however long they stood aside for the base."""


def gap(xy: tuple[float, float], walks: Sequence[HumanWalk], t: float, base_radius: float) -> tuple[float, str]:
    """The smallest edge-to-edge distance from a base at xy to a person at sim time t, and who (inf if nobody)."""
    best, who = math.inf, ""
    for w in walks:
        d = math.dist(xy, w.position(t)) - w.radius - base_radius
        if d < best:
            best, who = d, w.name
    return best, who


def step_people(walks: list[HumanWalk], xy: tuple[float, float], t: float, base_radius: float) -> None:
    """Let each person take their step from sim time t to t + DT unless it brings them within PERSONAL_GAP of a
    base at xy: then they stand (their walk starts DT later)."""
    for k, w in enumerate(walks):
        there = w.position(t + DT)
        if math.dist(there, xy) - w.radius - base_radius < PERSONAL_GAP and math.dist(there, xy) < math.dist(w.position(t), xy):
            walks[k] = replace(w, start_time=w.start_time + DT)


def stand_among(walks: Sequence[HumanWalk], xy: tuple[float, float], start: float, duration: float, base_radius: float) -> tuple[HumanWalk, ...]:
    """The people's walks after the base stood at xy for `duration` sim seconds from `start`."""
    out = list(walks)
    t = start
    while t < start + duration:
        step_people(out, xy, t, base_radius)
        t += DT
    return tuple(out)


def drive_among(path: Path, turn: float, duration: float, time: TimeModel, start: float, walks: Sequence[HumanWalk], base_radius: float) -> Drive:
    """Follow a move of `duration` sim seconds (path, turn) from sim time `start` among the walks."""

    def at(elapsed: float) -> tuple[float, float]:
        return path.prefix(time.progress(elapsed, path.length, turn)).points[-1]

    def soon(xy: tuple[float, float], now: float) -> float:
        """The smallest gap a base standing at xy would have over the next LOOKAHEAD_S seconds."""
        return min(gap(xy, people, now + k * LOOK_STEP, base_radius)[0] for k in range(int(LOOKAHEAD_S / LOOK_STEP) + 1))

    people = list(walks)
    t, elapsed, furthest, waited, stuck = start, 0.0, 0.0, 0.0, 0.0
    closest, _ = gap(at(0.0), people, t, base_radius)
    while elapsed < duration:
        ahead = min(duration, elapsed + DT)
        step = ahead
        if soon(at(ahead), t + DT) < CLEARANCE:  # stand, back off or (a person coming from behind) go on, whichever keeps furthest
            moves = (elapsed, max(0.0, elapsed - DT), ahead)
            step = max(moves, key=lambda e: (gap(at(e), people, t + DT, base_radius)[0], e == elapsed))
        if step > furthest:
            furthest, stuck = step, 0.0
        else:
            waited, stuck = waited + DT, stuck + DT
            if stuck > PATIENCE_S:
                _, who = gap(at(elapsed), people, t, base_radius)
                return Drive(t - start, elapsed, waited, who, closest, tuple(people))
        step_people(people, at(step), t, base_radius)
        elapsed, t = step, t + DT
        closest = min(closest, gap(at(elapsed), people, t, base_radius)[0])
    return Drive(t - start, elapsed, waited, None, closest, tuple(people))
