"""The simulated-time model of every action (thesis Ch. 5 and 6.3: a region is done on entry, an exact
pose costs the slow final alignment; about 10 s against 30 s from the search pose in experiment 1)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TimeModel:
    """Durations in simulated seconds; a holonomic base translates and turns at the same time."""

    speed: float = 0.3
    turn_rate: float = 0.5
    startup_s: float = 4.0
    alignment_s: float = 20.0
    localise_s: float = 0.5
    detect_s: float = 2.0
    arm_speed: float = 0.6
    """The arm's fastest joint (rad/s) on joint-space moves."""
    line_speed: float = 0.05
    """The gripper's speed (m/s) on straight lines: approach, lift, the start of the retreat."""
    close_s: float = 1.5
    plan_s: float = 0.5
    """Planning and checking one grasp type's motion."""
    tray_s: float = 5.0
    deliver_s: float = 5.0

    def moving(self, length: float, turn_deg: float) -> float:
        """Time spent in motion (translation and turn together) for `length` metres and `turn_deg` degrees."""
        return max(length / self.speed, math.radians(abs(turn_deg)) / self.turn_rate)

    def travel(self, length: float, turn_deg: float, exact: bool) -> float:
        """Time to drive `length` metres while turning `turn_deg`; plus the final alignment for an exact pose."""
        if length <= 0.0 and abs(turn_deg) <= 0.0:
            return 0.0
        return self.startup_s + self.moving(length, turn_deg) + (self.alignment_s if exact else 0.0)

    def arm_move(self, travel_rad: float) -> float:
        """Time of a joint-space arm move whose most-travelled joint turns `travel_rad`."""
        return travel_rad / self.arm_speed

    def arm_line(self, length: float) -> float:
        """Time of a straight gripper line of `length` metres."""
        return length / self.line_speed

    def progress(self, elapsed: float, length: float, turn_deg: float) -> float:
        """Fraction of the path and of the turn done `elapsed` seconds into a move: none during start-up, then evenly."""
        moving = self.moving(length, turn_deg)
        if moving <= 0.0:
            return 1.0
        return min(1.0, max(0.0, (elapsed - self.startup_s) / moving))
