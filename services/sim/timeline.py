"""The one clock of a shared world (several robots' Simulations on one PyBullet world, fleet.py): the world's now is
the latest moment any robot has simulated, on the logs' timeline; a robot that stood idle meanwhile joins it there
(`now_ns`), and drives are stepped in clock order, so every step of a drive sees the others as they are at its
own moment and no robot's drive runs ahead of another robot's drive under way (`wait_turn`)."""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Protocol

TURN_POLL_S = 0.05
"""How often a drive waiting for its turn looks again without being told (a stop flag set from a callback)."""


class Clocked(Protocol):
    """What the timeline reads of a robot's Simulation."""

    stop_flag: threading.Event

    @property
    def driving_now(self) -> bool: ...

    def clock_ns(self, sim_time: float | None = None) -> int: ...


class Timeline:
    """The robots of one world and their clocks: each keeps its own sim time, offset by its own epoch, all on one
    timeline."""

    def __init__(self, members: Sequence[Clocked] = ()) -> None:
        self.members = list(members)
        self.changed = threading.Condition()

    def now_ns(self) -> int:
        """The world's now on the logs' timeline: the latest moment a robot of it has reached."""
        return max(s.clock_ns() for s in self.members)

    def behind(self, sim: Clocked) -> bool:
        """Whether another robot's drive under way is at an earlier moment than `sim`'s clock."""
        mine = sim.clock_ns()
        return any(o is not sim and o.driving_now and o.clock_ns() < mine for o in self.members)

    def wait_turn(self, sim: Clocked) -> None:
        """Block (without the world's lock) until no other robot's drive is behind `sim`'s clock, or `sim` is told to
        stop: the robot furthest behind always goes on, so two drives never wait for each other."""
        with self.changed:
            while self.behind(sim) and not sim.stop_flag.is_set():
                self.changed.wait(TURN_POLL_S)
        time.sleep(0)  # give up the interpreter between two steps: a call waiting for the world's lock gets it now

    def moved(self) -> None:
        """Tell the drives waiting for their turn that a clock moved on or a drive ended."""
        with self.changed:
            self.changed.notify_all()
