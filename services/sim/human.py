"""People walking routes at constant speed from a start time, standing a while at waypoints: where they are
and how fast they move at any sim time (closed form: they do not react to the robot, which yields to them)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

from shared.environment import Walker
from shared.geometry import Point2


@dataclass(frozen=True)
class HumanWalk:
    """A walk: waypoints (m), speed (m/s), the sim time it starts, the person's radius, the seconds they stand at
    each waypoint (missing ones 0) and their name."""

    path: tuple[tuple[float, float], ...]
    speed: float
    start_time: float
    radius: float = 0.25
    pauses: tuple[float, ...] = ()
    name: str = "person"
    held_s: float = 0.0
    """How long they have been standing for a robot in their way, without a step."""
    right_of_way: tuple[tuple[float, float], ...] = ()
    """The way ahead of a walker the base must let by (another robot whose drive was committed first): held up by
    them with no way round, the base gets off it (crowd.CrowdDrive)."""

    @staticmethod
    def of(walker: Walker, t0: float = 0.0) -> HumanWalk:
        """The walk of a scenario's walker, its start counted from sim time t0."""
        return HumanWalk(tuple(Point2.pairs(walker.route)), walker.speed, t0 + walker.start_s, walker.r, tuple(walker.pauses), walker.name)

    def _pause(self, k: int) -> float:
        """Seconds stood at waypoint k."""
        return self.pauses[k] if k < len(self.pauses) else 0.0

    def position(self, t: float) -> tuple[float, float]:
        """Where the person is at sim time t: the first waypoint before the start, the last after the end."""
        left = max(0.0, t - self.start_time)
        for k, (a, b) in enumerate(zip(self.path, self.path[1:])):
            left -= self._pause(k)
            if left <= 0:
                return a
            seg = math.dist(a, b) / self.speed
            if left <= seg:
                f = left / seg if seg > 0 else 1.0
                return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
            left -= seg
        return self.path[-1]

    def turned_back(self, t: float) -> HumanWalk:
        """The walk of someone who gives up going on at sim time t: back from where they are along the way they
        came, to where they set off (a way they walked, so a free one), without pauses."""
        here = self.position(t)
        left = max(0.0, t - self.start_time)
        came = [self.path[0]]
        for k, (a, b) in enumerate(zip(self.path, self.path[1:])):
            left -= self._pause(k) + math.dist(a, b) / self.speed
            if left < 0:
                break
            came.append(b)
        return HumanWalk((here, *reversed(came)), self.speed, t, self.radius, (), self.name)

    def velocity(self, t: float, dt: float = 0.1) -> tuple[float, float]:
        """Their velocity (m/s) at sim time t, from where they are dt later."""
        (x0, y0), (x1, y1) = self.position(t), self.position(t + dt)
        return (x1 - x0) / dt, (y1 - y0) / dt

    @property
    def end_time(self) -> float:
        """When the walk is over."""
        walking = sum(math.dist(a, b) for a, b in zip(self.path, self.path[1:])) / self.speed
        return self.start_time + walking + sum(self._pause(k) for k in range(len(self.path) - 1))

    def walking(self, t: float) -> bool:
        """Whether the person is still under way at sim time t."""
        return self.start_time <= t < self.end_time


@dataclass
class People:
    """The people of one world and who of them walk_human started: their walks timed on the logs' timeline from
    `epoch_ns` (wall-clock ns), so the robots of a shared world, each on its own clock, all see the same people
    (Simulation.people shifts them to the robot's clock)."""

    walks: list[HumanWalk] = field(default_factory=list)
    human_name: str | None = None
    epoch_ns: int = field(default_factory=time.time_ns)

    def seen_from(self, epoch_ns: int) -> list[HumanWalk]:
        """The walks timed on a clock whose time 0 is `epoch_ns`."""
        shift = (epoch_ns - self.epoch_ns) / 1e9
        return [replace(w, start_time=w.start_time - shift) for w in self.walks] if shift else list(self.walks)

    def set_from(self, epoch_ns: int, walks: list[HumanWalk]) -> None:
        """Replace the walks with `walks` timed on a clock whose time 0 is `epoch_ns`."""
        shift = (epoch_ns - self.epoch_ns) / 1e9
        self.walks = [replace(w, start_time=w.start_time + shift) for w in walks] if shift else list(walks)
