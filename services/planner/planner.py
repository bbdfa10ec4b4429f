"""The planner's one entry point: ground, compile, search with the chosen algorithm, validate."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

from services.planner.compact import compile_task
from services.planner.heuristics import Relaxation
from services.planner.instantiate import instantiate
from services.planner.model import Problem
from services.planner.search import Limits, astar, greedy_best_first
from services.planner.validate import validate

SearchName = Literal["astar", "gbfs"]
SEARCHES: tuple[SearchName, ...] = ("astar", "gbfs")


@dataclass(frozen=True, slots=True)
class Plan:
    """A validated plan and what it cost to find."""

    steps: list[tuple[str, tuple[str, ...]]]
    search: SearchName
    expanded: int
    evaluated: int
    seconds: float


def solve(problem: Problem, search: SearchName = "astar", limits: Limits = Limits()) -> Plan:
    """Plan with A* + h_max (shortest plan) or greedy best-first + h_FF; raises NoPlan when there is none."""
    t0 = time.perf_counter()
    task = compile_task(instantiate(problem))
    relaxation = Relaxation(task)
    if search == "astar":
        result = astar(task, relaxation.hmax, limits)
    else:
        result = greedy_best_first(task, relaxation.hff, limits)
    steps = [(task.actions[op].name, task.actions[op].args) for op in result.ops]
    validate(problem, steps)
    return Plan(steps, search, result.expanded, result.evaluated, time.perf_counter() - t0)
