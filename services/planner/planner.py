"""The planner's one entry point: normalise, ground, compile, search with the chosen algorithm, validate."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

from services.planner.compact import compile_task
from services.planner.heuristics import Relaxation
from services.planner.instantiate import instantiate
from services.planner.model import Problem
from services.planner.normalize import GOAL_ACTION
from services.planner.search import Limits, astar, greedy_best_first
from services.planner.validate import InvalidPlan, validate

SearchName = Literal["astar", "gbfs"]
SEARCHES: tuple[SearchName, ...] = ("astar", "gbfs")


@dataclass(frozen=True, slots=True)
class Plan:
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
    task = compile_task(instantiate(problem))
    relaxation = Relaxation(task)
    if search == "astar":
        result = astar(task, relaxation.hmax if task.unit_cost else relaxation.hmax_cost, limits)
    else:
        result = greedy_best_first(task, relaxation.hff, limits)
    steps = [(task.actions[op].name, task.actions[op].args) for op in result.ops if task.actions[op].name != GOAL_ACTION]
    cost = validate(problem, steps)
    found = sum(task.cost[op] for op in result.ops if task.actions[op].name != GOAL_ACTION)
    if cost != found:
        raise InvalidPlan(f"plan cost {found} found by the search, {cost} on validation")
    return Plan(steps, cost, search, result.expanded, result.evaluated, time.perf_counter() - t0)
