"""Delete-relaxation heuristics on int arrays: h_max (admissible, for A*; layered when every action
costs 1, a bucket-queue Dijkstra over action costs otherwise) and h_FF (for greedy best-first; with
action costs it weighs each action by cost + 1, as Fast Downward's 'plusone', so zero-cost actions
still count), computed by a forward exploration from the state's true facts."""

from __future__ import annotations

import math

from services.planner.compact import CompactTask

INF = math.inf
BUCKETS = 64
"""Action costs above this are divided (rounded down) by max cost // BUCKETS before the bucket
queues use them, so large costs (parcprinter's run to 10^5) do not make the queues huge; h_max
multiplies back, and stays admissible and consistent because each cost only shrinks."""


class Relaxation:
    """Per-task tables for the relaxed exploration; fact index n is a virtual 'always true' fact."""

    def __init__(self, task: CompactTask) -> None:
        n = len(task.facts)
        self._n = n
        self._pre_of: list[list[int]] = [[] for _ in range(n + 1)]
        for op, pre in enumerate(task.pre_facts):
            for f in pre or (n,):
                self._pre_of[f].append(op)
        self._pre_count = [len(pre) or 1 for pre in task.pre_facts]
        self._shift = max(self._pre_count, default=1).bit_length()
        self._count_mask = (1 << self._shift) - 1
        self._pre_facts = task.pre_facts
        self._add_facts = task.add_facts
        self._goal_facts = task.goal_facts
        self._goal = task.goal
        self._is_goal = bytearray(n + 1)
        for g in task.goal_facts:
            self._is_goal[g] = 1
        self._unreached = [INF] * (n + 1)
        top = max(task.cost, default=1)
        self._scale = 1 if top <= BUCKETS else top // BUCKETS
        self._cost = [c // self._scale for c in task.cost]
        self._weight = [1] * len(task.cost) if task.unit_cost else [c + 1 for c in self._cost]

    def hmax(self, state: int, facts: list[int]) -> float:
        """The cost of the most expensive goal fact when every precondition costs its max (admissible)."""
        left = (self._goal & ~state).bit_count()
        if not left:
            return 0
        pre_of, add_facts, is_goal = self._pre_of, self._add_facts, self._is_goal
        counter = self._pre_count[:]
        seen = bytearray(self._n + 1)
        for f in facts:
            seen[f] = 1
        layer = facts + [self._n]
        level = 0
        while layer:
            level += 1
            nxt: list[int] = []
            for f in layer:
                for op in pre_of[f]:
                    c = counter[op] - 1
                    counter[op] = c
                    if not c:
                        for g in add_facts[op]:
                            if not seen[g]:
                                seen[g] = 1
                                nxt.append(g)
                                if is_goal[g]:
                                    left -= 1
                                    if not left:
                                        return level
            layer = nxt
        return INF

    def hmax_cost(self, state: int, facts: list[int]) -> float:
        """h_max over action costs: the costliest goal fact, each fact costing its cheapest achiever's
        cost plus its costliest precondition (admissible)."""
        if not (self._goal & ~state):
            return 0
        pre_of, add_facts, is_goal, cost = self._pre_of, self._add_facts, self._is_goal, self._cost
        counter = self._pre_count[:]
        dist = self._unreached[:]
        for f in facts:
            dist[f] = 0
        dist[self._n] = 0
        buckets: list[list[int]] = [facts + [self._n]]
        left = len(self._goal_facts)
        k = 0
        while k < len(buckets):
            for f in buckets[k]:
                if dist[f] != k:
                    continue
                if is_goal[f]:
                    left -= 1
                    if not left:
                        return k * self._scale
                for op in pre_of[f]:
                    c = counter[op] - 1
                    counter[op] = c
                    if not c:
                        nd = k + cost[op]
                        for g in add_facts[op]:
                            if nd < dist[g]:
                                dist[g] = nd
                                while len(buckets) <= nd:
                                    buckets.append([])
                                buckets[nd].append(g)
            k += 1
        return INF

    def hff(self, state: int, facts: list[int]) -> float:
        """The size of a relaxed plan read back from the h_add cheapest achievers (as in FF)."""
        if not (self._goal & ~state):
            return 0
        pre_of, add_facts, is_goal, weight = self._pre_of, self._add_facts, self._is_goal, self._weight
        shift, count_mask = self._shift, self._count_mask
        # Per op, (sum of its preconditions' costs so far) << shift | (preconditions not yet reached).
        pending = self._pre_count[:]
        dist = self._unreached[:]
        achiever = [-1] * (self._n + 1)
        for f in facts:
            dist[f] = 0
        dist[self._n] = 0
        buckets: list[list[int]] = [facts + [self._n]]
        left = len(self._goal_facts)
        k = 0
        while k < len(buckets) and left:
            step = (k << shift) - 1
            for f in buckets[k]:
                if dist[f] != k:
                    continue
                if is_goal[f]:
                    left -= 1
                    if not left:
                        break
                for op in pre_of[f]:
                    v = pending[op] + step
                    pending[op] = v
                    if not v & count_mask:
                        nd = (v >> shift) + weight[op]
                        for g in add_facts[op]:
                            if nd < dist[g]:
                                dist[g] = nd
                                achiever[g] = op
                                while len(buckets) <= nd:
                                    buckets.append([])
                                buckets[nd].append(g)
            k += 1
        if left:
            return INF
        return self._relaxed_plan_size(achiever)

    def _relaxed_plan_size(self, achiever: list[int]) -> int:
        """Weigh the distinct achievers needed to support the goal, walking back from it."""
        pre_facts, weight = self._pre_facts, self._weight
        in_plan = bytearray(len(pre_facts))
        closed = bytearray(self._n + 1)
        for g in self._goal_facts:
            closed[g] = 1
        stack = list(self._goal_facts)
        size = 0
        while stack:
            op = achiever[stack.pop()]
            if op >= 0 and not in_plan[op]:
                in_plan[op] = 1
                size += weight[op]
                for p in pre_facts[op]:
                    if not closed[p]:
                        closed[p] = 1
                        stack.append(p)
        return size
