"""Which robot of a fleet gets a fetch: the one that would finish it first, counting the tasks it has queued
(when it is free), where it starts from (the user, where its last task ends, if busy; where it is, if not) and
the fetch's own estimate from there (services/sim/estimate.py). The bench and `srs fetch` both choose so."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

Spot = tuple[float, float]


@dataclass(frozen=True)
class Load:
    """A robot as the dispatcher sees it: when it is free (sim seconds from now) and where it starts the new task."""

    free_in_s: float
    start: Spot


def earliest_finish(loads: Mapping[str, Load], fetch_s: Callable[[str, Spot], float]) -> tuple[str, float]:
    """The robot (of `loads`, in their order on ties) that would finish the fetch first, and in how many seconds:
    when it is free plus `fetch_s(robot, start)`; the first robot and inf if none can do it."""
    best, finish = next(iter(loads)), math.inf
    for name, load in loads.items():
        eta = load.free_in_s + fetch_s(name, load.start)
        if eta < finish:
            best, finish = name, eta
    return best, finish
