"""Find the actions applicable in a state quickly: each action is filed under one of its
preconditions, so only actions filed under a fact the state holds are tested."""

from __future__ import annotations

from services.planner.compact import CompactTask


def true_facts(state: int) -> list[int]:
    """The indices of the facts set in a state bitmask, ascending."""
    out: list[int] = []
    while state:
        low = state & -state
        out.append(low.bit_length() - 1)
        state ^= low
    return out


class SuccessorGenerator:
    """Applicable actions of a compact task, filed under their least-shared precondition."""

    def __init__(self, task: CompactTask) -> None:
        uses = [0] * len(task.facts)
        for pre in task.pre_facts:
            for f in pre:
                uses[f] += 1
        self._always: list[int] = []
        self._by_fact: list[list[int]] = [[] for _ in task.facts]
        for op, pre in enumerate(task.pre_facts):
            if pre:
                self._by_fact[min(pre, key=uses.__getitem__)].append(op)
            else:
                self._always.append(op)
        self._pre = task.pre

    def applicable(self, state: int, facts: list[int]) -> list[int]:
        """Actions whose preconditions all hold in `state` (whose true facts are `facts`)."""
        pre = self._pre
        by_fact = self._by_fact
        out = list(self._always)
        for f in facts:
            for op in by_fact[f]:
                p = pre[op]
                if state & p == p:
                    out.append(op)
        return out
