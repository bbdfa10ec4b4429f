"""The planner's one entry point: normalise, ground, compile, search with the chosen algorithm, validate."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

from services.planner.compact import CompactTask
from services.planner.direct import ground_compact
from services.planner.heuristics import Relaxation
from services.planner.model import Problem
from services.planner.normalize import GOAL_ACTION
from services.planner.search import Limits, SearchResult, astar, greedy_best_first
from services.planner.validate import InvalidPlan, validate

if TYPE_CHECKING:
    from shared.messages.planner import SearchName

Search = Callable[[CompactTask, Relaxation, Limits], SearchResult]
SEARCHES: dict[SearchName, Search] = {
    "astar": lambda task, relax, limits: astar(task, relax.hmax if task.unit_cost else relax.hmax_cost, limits),
    "gbfs": lambda task, relax, limits: greedy_best_first(task, relax.hff, limits),
}
"""The one registry of searches: A* + h_max finds the cheapest plan, greedy best-first + h_FF a quick one."""


class Plan(NamedTuple):
    """A validated plan, its cost (its length when the problem has no total-cost metric), and what it
    took to find."""

    steps: list[tuple[str, tuple[str, ...]]]
    cost: int
    search: SearchName
    expanded: int
    evaluated: int
    seconds: float


def solve(problem: Problem, search: SearchName = "astar", limits: Limits = Limits()) -> Plan:
    """Plan with A* + h_max (cheapest plan) or greedy best-first + h_FF; raises NoPlan when there is none."""
    t0 = time.perf_counter()
    task = ground_compact(problem)
    result = SEARCHES[search](task, Relaxation(task), limits)
    steps = [(task.actions[op].name, task.actions[op].args) for op in result.ops if task.actions[op].name != GOAL_ACTION]
    cost = validate(problem, steps)
    found = sum(task.cost[op] for op in result.ops if task.actions[op].name != GOAL_ACTION)
    if cost != found:
        raise InvalidPlan(f"plan cost {found} found by the search, {cost} on validation")
    return Plan(steps, cost, search, result.expanded, result.evaluated, time.perf_counter() - t0)
