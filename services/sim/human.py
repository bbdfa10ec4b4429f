"""A person walking a polyline at constant speed from a start time: where they are at any sim time."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class HumanWalk:
    """A walk: waypoints (m), speed (m/s), the sim time it starts and the person's radius."""

    path: tuple[tuple[float, float], ...]
    speed: float
    start_time: float
    radius: float = 0.25

    def position(self, t: float) -> tuple[float, float]:
        """Where the person is at sim time t: the first waypoint before the start, the last after the end."""
        left = max(0.0, t - self.start_time) * self.speed
        for a, b in zip(self.path, self.path[1:]):
            seg = math.dist(a, b)
            if left <= seg and seg > 0:
                f = left / seg
                return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
            left -= seg
        return self.path[-1]

    def walking(self, t: float) -> bool:
        """Whether the person is still under way at sim time t."""
        length = sum(math.dist(a, b) for a, b in zip(self.path, self.path[1:]))
        return self.start_time <= t < self.start_time + length / self.speed
