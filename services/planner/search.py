"""Forward state-space search over a compact task: A* (optimal with an admissible heuristic) and
greedy best-first, both bounded by a time and a memory limit."""

from __future__ import annotations

import heapq
import sys
import time
from collections.abc import Callable
from typing import NamedTuple

from services.planner.compact import CompactTask
from services.planner.heuristics import INF
from services.planner.successors import SuccessorGenerator, true_facts
from shared.errors import DomainError
from shared.messages.error_codes import ErrorCode

Heuristic = Callable[[int, list[int]], float]
NODE_BYTES = 230
"""Bytes a stored state costs beyond its int (dict slots, parent tuple, heap entry): tracemalloc
measured 130-230 on gripper, logistics and depot with A*, so the estimate errs on the safe side."""


class NoPlan(DomainError):
    """The search ended without a plan; the message says why."""

    code: ErrorCode = "no_solution"


class GoalUnreachable(NoPlan):
    """No plan exists: the search proved the goal unreachable."""


class LimitReached(NoPlan):
    """The time or memory limit stopped the search before it found a plan."""


class Limits(NamedTuple):
    """Per-request bounds: wall-clock seconds, and MB of memory the search may hold."""

    time_s: float = 10.0
    memory_mb: float = 1024.0


class SearchResult(NamedTuple):
    """The plan as action indices of the compact task, and how much work finding it took."""

    ops: list[int]
    expanded: int
    evaluated: int


class _Budget:
    """Checks the clock at every expansion and, every few hundred, the memory the search holds,
    estimated from the number of stored states (per request, whatever else the process runs)."""

    def __init__(self, limits: Limits, state_bytes: int) -> None:
        self._limits = limits
        self._deadline = time.perf_counter() + limits.time_s
        self._max_states = limits.memory_mb * 2**20 / (state_bytes + NODE_BYTES)

    def check(self, expanded: int, stored: int) -> None:
        """Raise LimitReached if the time or memory limit is exceeded."""
        if time.perf_counter() > self._deadline:
            raise LimitReached(f"time limit of {self._limits.time_s:g} s hit after {expanded} expansions")
        if stored > self._max_states:
            raise LimitReached(f"memory limit of {self._limits.memory_mb:g} MB hit after {expanded} expansions")


def _extract(parent: dict[int, tuple[int, int] | None], state: int) -> list[int]:
    """Follow parent links back from `state` to the start and return the actions in order."""
    ops: list[int] = []
    link = parent[state]
    while link is not None:
        state, op = link
        ops.append(op)
        link = parent[state]
    ops.reverse()
    return ops


def _relaxed_unreachable() -> GoalUnreachable:
    """The error for a goal that cannot be reached even when delete effects are ignored."""
    return GoalUnreachable("goal unreachable: not even reachable when delete effects are ignored")


def _exhausted(states: int) -> GoalUnreachable:
    """The error for a goal that no reachable state satisfies."""
    return GoalUnreachable(f"goal unreachable: search space exhausted after {states} states")


def astar(task: CompactTask, h: Heuristic, limits: Limits) -> SearchResult:
    """A* ordered by (g + h, h, insertion), g summing action costs; with an admissible h the plan is cheapest."""
    succ = SuccessorGenerator(task)
    add, delete, goal, cost = task.add, task.delete, task.goal, task.cost
    budget = _Budget(limits, sys.getsizeof(1 << len(task.facts)))
    start = task.init
    h0 = h(start, true_facts(start))
    if h0 == INF:
        raise _relaxed_unreachable()
    g = {start: 0}
    hval = {start: h0}
    parent: dict[int, tuple[int, int] | None] = {start: None}
    heap = [(h0, h0, 0, start)]
    tie = expanded = 0
    while heap:
        f, hs, _, s = heapq.heappop(heap)
        gs = g[s]
        if f - hs != gs:
            continue
        if s & goal == goal:
            return SearchResult(_extract(parent, s), expanded, len(hval))
        expanded += 1
        budget.check(expanded, len(parent))
        for op in succ.applicable(s, true_facts(s)):
            t = (s & ~delete[op]) | add[op]
            ng = gs + cost[op]
            if ng < g.get(t, INF):
                ht = hval.get(t)
                if ht is None:
                    ht = h(t, true_facts(t))
                    hval[t] = ht
                if ht == INF:
                    continue
                g[t] = ng
                parent[t] = (s, op)
                tie += 1
                heapq.heappush(heap, (ng + ht, ht, tie, t))
    raise _exhausted(len(g))


def greedy_best_first(task: CompactTask, h: Heuristic, limits: Limits) -> SearchResult:
    """Greedy best-first ordered by (h, insertion), each state evaluated once; fast, not optimal."""
    succ = SuccessorGenerator(task)
    add, delete, goal = task.add, task.delete, task.goal
    budget = _Budget(limits, sys.getsizeof(1 << len(task.facts)))
    start = task.init
    parent: dict[int, tuple[int, int] | None] = {start: None}
    if start & goal == goal:
        return SearchResult([], 0, 0)
    h0 = h(start, true_facts(start))
    if h0 == INF:
        raise _relaxed_unreachable()
    heap = [(h0, 0, start)]
    tie = expanded = 0
    while heap:
        _, _, s = heapq.heappop(heap)
        expanded += 1
        budget.check(expanded, len(parent))
        for op in succ.applicable(s, true_facts(s)):
            t = (s & ~delete[op]) | add[op]
            if t in parent:
                continue
            parent[t] = (s, op)
            if t & goal == goal:
                return SearchResult(_extract(parent, t), expanded, len(parent))
            ht = h(t, true_facts(t))
            if ht != INF:
                tie += 1
                heapq.heappush(heap, (ht, tie, t))
    raise _exhausted(len(parent))
