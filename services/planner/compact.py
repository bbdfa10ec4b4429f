"""Compile a ground task into the compact form the search runs on: facts are ints, states and
action conditions are int bitmasks, negative conditions become complement facts, and actions
unreachable from the start or irrelevant to the goal are dropped."""

from __future__ import annotations

from typing import NamedTuple

from services.planner.instantiate import GroundAction, GroundTask
from services.planner.model import Atom

Fact = Atom
"""A fact is an atom, or its complement ('not', pred, args...) standing for 'atom does not hold'."""


def complement(atom: Atom) -> Fact:
    """The fact that holds exactly when `atom` does not ('not' is reserved, so it cannot clash)."""
    return ("not", *atom)


class CompactTask(NamedTuple):
    """A pure STRIPS task over int facts; op i has masks pre[i], add[i], delete[i]."""

    facts: tuple[Fact, ...]
    init: int
    goal: int
    goal_facts: tuple[int, ...]
    pre: tuple[int, ...]
    add: tuple[int, ...]
    delete: tuple[int, ...]
    pre_facts: tuple[tuple[int, ...], ...]
    add_facts: tuple[tuple[int, ...], ...]
    actions: tuple[GroundAction, ...]
    cost: tuple[int, ...]
    unit_cost: bool


class _Op(NamedTuple):
    """An action over named facts, while compiling."""

    action: GroundAction
    pre: frozenset[Fact]
    add: frozenset[Fact]
    delete: frozenset[Fact]


def _positive_form(task: GroundTask) -> tuple[frozenset[Fact], frozenset[Fact], list[_Op]]:
    """Init, goal and actions with each negated atom replaced by its complement fact; adding a
    fact the action requires is a no-op, so such add effects are dropped."""
    negated = set(task.goal_neg).union(*(a.pre_neg for a in task.actions))
    init = task.init | {complement(a) for a in negated if a not in task.init}
    goal = task.goal_pos | {complement(a) for a in task.goal_neg}
    ops = []
    for a in task.actions:
        pre, add, delete = a.pre_pos, a.add, a.delete
        if negated:
            if a.pre_neg:
                pre = pre | {complement(x) for x in a.pre_neg}
            if not negated.isdisjoint(a.delete):
                add = add | {complement(x) for x in a.delete if x in negated}
            if not negated.isdisjoint(a.add):
                delete = delete | {complement(x) for x in a.add if x in negated}
        ops.append(_Op(a, pre, add if add.isdisjoint(pre) else add - pre, delete))
    return init, goal, ops


def _reachable(init: frozenset[Fact], ops: list[_Op]) -> list[_Op]:
    """Actions whose preconditions are reachable when delete effects are ignored."""
    reached = set(init)
    pending = ops
    while True:
        waiting = []
        for op in pending:
            if op.pre <= reached:
                reached |= op.add
            else:
                waiting.append(op)
        if len(waiting) == len(pending):
            return [op for op in ops if op.pre <= reached]
        pending = waiting


def _relevant(goal: frozenset[Fact], ops: list[_Op]) -> tuple[set[Fact], list[_Op]]:
    """Facts that matter for the goal, and the actions that change one, trimmed to those facts."""
    relevant = set(goal)
    size = -1
    while size != len(relevant):
        size = len(relevant)
        for op in ops:
            if not relevant.isdisjoint(op.add) or not relevant.isdisjoint(op.delete):
                relevant |= op.pre
    kept = [
        _Op(op.action, op.pre, op.add & relevant, op.delete & relevant)
        for op in ops
        if not relevant.isdisjoint(op.add) or not relevant.isdisjoint(op.delete)
    ]
    return relevant, kept


def compile_task(task: GroundTask) -> CompactTask:
    """The compact task equivalent to `task` for the purpose of finding plans."""
    init, goal, ops = _positive_form(task)
    relevant, ops = _relevant(goal, _reachable(init, ops))
    facts = tuple(sorted(relevant, key=repr))
    index = {f: i for i, f in enumerate(facts)}

    def indices(fs: frozenset[Fact] | set[Fact]) -> tuple[int, ...]:
        """The ascending indices of a set of relevant facts."""
        return tuple(sorted(map(index.__getitem__, fs)))

    def mask(ids: tuple[int, ...]) -> int:
        """The bitmask of a set of fact indices."""
        m = 0
        for i in ids:
            m |= 1 << i
        return m

    pre_facts = tuple([indices(op.pre) for op in ops])
    add_facts = tuple([indices(op.add) for op in ops])
    goal_facts = indices(goal)
    cost = tuple([op.action.cost for op in ops])
    return CompactTask(
        facts=facts,
        init=mask(indices(init & relevant)),
        goal=mask(goal_facts),
        goal_facts=goal_facts,
        pre=tuple(map(mask, pre_facts)),
        add=tuple(map(mask, add_facts)),
        delete=tuple([mask(indices(op.delete)) for op in ops]),
        pre_facts=pre_facts,
        add_facts=add_facts,
        actions=tuple([op.action for op in ops]),
        cost=cost,
        unit_cost=all(c == 1 for c in cost),
    )
