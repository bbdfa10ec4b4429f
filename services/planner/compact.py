"""Compile a ground task into the compact form the search runs on: facts are ints, states and
action conditions are int bitmasks, negative conditions become complement facts, and actions
unreachable from the start or irrelevant to the goal are dropped."""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import NamedTuple, TypeVar

from services.planner.instantiate import GroundTask
from services.planner.model import Atom

Fact = Atom
"""A fact is an atom, or its complement ('not', pred, args...) standing for 'atom does not hold'."""


def complement(atom: Atom) -> Fact:
    """The fact that holds exactly when `atom` does not ('not' is reserved, so it cannot clash)."""
    return ("not", *atom)


class Instance(NamedTuple):
    """What a plan step and its cost need of one ground action: its name, arguments and cost."""

    name: str
    args: tuple[str, ...]
    cost: int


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
    actions: tuple[Instance, ...]
    cost: tuple[int, ...]
    unit_cost: bool


F = TypeVar("F", bound=Hashable)
Op = tuple[Instance, frozenset[F], frozenset[F], frozenset[F]]
"""An action over facts (named ones, or ints a grounder interned them to), while compiling: what it
is, its preconditions, adds and deletes (a plain tuple: one is made per ground action)."""


def _positive_form(task: GroundTask) -> tuple[frozenset[Fact], frozenset[Fact], list[Op[Fact]]]:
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
        ops.append((Instance(a.name, a.args, a.cost), pre, add if add.isdisjoint(pre) else add - pre, delete))
    return init, goal, ops


def _reachable(init: frozenset[F], ops: list[Op[F]]) -> list[Op[F]]:
    """Actions whose preconditions are reachable when delete effects are ignored."""
    reached = set(init)
    pending = ops
    while True:
        waiting = []
        for op in pending:
            if op[1] <= reached:
                reached |= op[2]
            else:
                waiting.append(op)
        if len(waiting) == len(pending):
            return [op for op in ops if op[1] <= reached]
        pending = waiting


def _relevant(goal: frozenset[F], ops: list[Op[F]]) -> tuple[set[F], list[Op[F]]]:
    """Facts that matter for the goal, and the actions that change one, trimmed to those facts."""
    relevant = set(goal)
    size = -1
    while size != len(relevant):
        size = len(relevant)
        for _, pre, add, delete in ops:
            if not relevant.isdisjoint(add) or not relevant.isdisjoint(delete):
                relevant |= pre
    kept: list[Op[F]] = [
        (action, pre, add & relevant, delete & relevant)
        for action, pre, add, delete in ops
        if not relevant.isdisjoint(add) or not relevant.isdisjoint(delete)
    ]
    return relevant, kept


def compile_task(task: GroundTask) -> CompactTask:
    """The compact task equivalent to `task` for the purpose of finding plans."""
    init, goal, ops = _positive_form(task)
    return compile_ops(init, goal, ops, _same)


def _same(fact: Fact) -> Fact:
    """A named fact is its own name."""
    return fact


def compile_ops(init: frozenset[F], goal: frozenset[F], ops: list[Op[F]], name: Callable[[F], Fact]) -> CompactTask:
    """The compact task of positive-form ops over facts F (named by `name`): the unreachable and
    irrelevant ones dropped, the facts that matter numbered in the order of their names' repr."""
    relevant, ops = _relevant(goal, _reachable(init, ops))
    ordered = sorted(relevant, key=lambda f: repr(name(f)))
    index = {f: i for i, f in enumerate(ordered)}.__getitem__
    bit = [1 << i for i in range(len(ordered))].__getitem__  # facts of a set are distinct: their sum is their union
    pre_facts = tuple([tuple(sorted(map(index, op[1]))) for op in ops])
    add_facts = tuple([tuple(sorted(map(index, op[2]))) for op in ops])
    goal_facts = tuple(sorted(map(index, goal)))
    cost = tuple([op[0].cost for op in ops])
    return CompactTask(
        facts=tuple(map(name, ordered)),
        init=sum(map(bit, map(index, init & relevant))),
        goal=sum(map(bit, goal_facts)),
        goal_facts=goal_facts,
        pre=tuple([sum(map(bit, f)) for f in pre_facts]),
        add=tuple([sum(map(bit, f)) for f in add_facts]),
        delete=tuple([sum(map(bit, map(index, op[3]))) for op in ops]),
        pre_facts=pre_facts,
        add_facts=add_facts,
        actions=tuple([op[0] for op in ops]),
        cost=cost,
        unit_cost=all(c == 1 for c in cost),
    )
