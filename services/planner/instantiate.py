"""Instantiate a lifted problem into ground actions, keeping only bindings that satisfy the static
preconditions (those no action changes; equality is one), which are then dropped from the actions.

Bindings are enumerated parameter by parameter; a static atom whose other arguments are already
bound proposes the candidates for the next parameter from an index of the initial state.
Conditional effects are compiled away per ground action: one variant per choice of which
effects fire, their conditions (or one negated literal of each) joining the precondition."""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from collections.abc import Callable, Iterator, Sequence
from operator import call, itemgetter
from typing import NamedTuple

from services.planner.model import Atom, Literal, Problem
from services.planner.normalize import CondEffect, StripsSchema, goal_literals, strips_schemas
from services.planner.sexpr import PddlError

MAX_VARIANTS = 1024
"""Most STRIPS variants one ground action's conditional effects may compile into."""


class GroundAction(NamedTuple):
    """One action instance over fluent atoms; `delete` excludes what `add` re-adds (add wins)."""

    name: str
    args: tuple[str, ...]
    pre_pos: frozenset[Atom]
    pre_neg: frozenset[Atom]
    add: frozenset[Atom]
    delete: frozenset[Atom]
    cost: int


class GroundTask(NamedTuple):
    """A ground STRIPS task with negative preconditions; static atoms are already compiled away."""

    init: frozenset[Atom]
    goal_pos: frozenset[Atom]
    goal_neg: frozenset[Atom]
    actions: tuple[GroundAction, ...]


_EMPTY: frozenset[Atom] = frozenset()

Template = Callable[[Sequence[str]], Atom]
"""An atom as a getter over a binding's value tuple [parameter values..., constants..., predicates...]."""


def fluent_predicates(schemas: list[StripsSchema]) -> set[str]:
    """Predicates some action adds or deletes, conditionally or not."""
    return {atom[0] for s in schemas for atom in s.add + s.delete} | {c.literal.atom[0] for s in schemas for c in s.conditional}


class _Schema:
    """An action schema with its atoms as templates over [parameter values..., constants..., predicates...],
    and the order its parameters are bound in: each next one proposed by a static atom whose other
    parameters are bound already where one exists (a join order, as classical translators use),
    else the one with the fewest objects."""

    def __init__(self, schema: StripsSchema, statics: set[str], init: frozenset[Atom], sizes: list[int]) -> None:
        # Plain loops rather than comprehensions: this runs once per schema, where each
        # comprehension's own call costs more than its few items (airport has ~40 schemas a task).
        self.schema = schema
        n = len(schema.parameters)
        slot: dict[str, int] = {}
        for p in schema.parameters:
            slot[p.name] = len(slot)
        pred_slot: dict[str, int] = {}
        fixed: list[str] = []
        atoms = [lit.atom for lit in schema.precondition]
        atoms += schema.add
        atoms += schema.delete
        for atom in atoms:
            for t in atom[1:]:
                if t not in slot:
                    slot[t] = n + len(fixed)
                    fixed.append(t)
            if atom[0] not in pred_slot:
                pred_slot[atom[0]] = n + len(fixed)
                fixed.append(atom[0])
        self.fixed = fixed
        self._slot = slot
        self._pred_slot = pred_slot
        self.static_ok = True
        static: list[tuple[Literal, list[int]]] = []
        for lit in schema.precondition:
            if lit.atom[0] in statics:
                slots = list(map(slot.__getitem__, lit.atom[1:]))
                if slots and min(slots) < n:
                    static.append((lit, slots))
                elif (lit.atom in init) != lit.positive:
                    self.static_ok = False
        self.static_checks: list[list[tuple[Template, bool]]] = [[] for _ in range(n)]
        self.generators: list[tuple[str, int, tuple[int, ...]] | None] = [None] * n
        if not static:
            self.order = sorted(range(n), key=sizes.__getitem__)
            return
        self.order = []
        if not self.static_ok:
            return
        bound: set[int] = set()
        while len(self.order) < n:
            pick = None
            for lit, slots in static:
                if not lit.positive:
                    continue
                free = [i for i in slots if i < n and i not in bound]
                if len(free) == 1 and slots.count(free[0]) == 1:
                    pick = free[0]
                    pos = slots.index(pick)
                    self.generators[pick] = (lit.atom[0], pos, tuple(slots[:pos] + slots[pos + 1 :]))
                    break
            if pick is None:
                pick = min((i for i in range(n) if i not in bound), key=sizes.__getitem__)
            self.order.append(pick)
            bound.add(pick)
        position = {p: k for k, p in enumerate(self.order)}
        for lit, slots in static:
            last = max(position[i] for i in slots if i < n)
            gen = self.generators[self.order[last]]
            if gen is not None and lit.positive and gen[0] == lit.atom[0] and len(slots) == len(gen[2]) + 1 and _is_generator(slots, gen):
                continue
            self.static_checks[last].append((self.template(lit.atom), lit.positive))

    def template(self, atom: Atom) -> Template:
        """The atom as a getter (a zero-arity atom is a one-item slice, so values must be a tuple)."""
        p = self._pred_slot[atom[0]]
        return itemgetter(p, *map(self._slot.__getitem__, atom[1:])) if len(atom) > 1 else itemgetter(slice(p, p + 1))

    def templates(self, statics: set[str]) -> tuple[list[Template], list[Template], list[Template], list[Template]]:
        """Getters of the fluent preconditions (positive, negative), adds and deletes; built only for
        schemas that have bindings."""
        pos: list[Template] = []
        neg: list[Template] = []
        for lit in self.schema.precondition:
            if lit.atom[0] not in statics:
                (pos if lit.positive else neg).append(self.template(lit.atom))
        return pos, neg, list(map(self.template, self.schema.add)), list(map(self.template, self.schema.delete))


def _is_generator(slots: list[int], gen: tuple[str, int, tuple[int, ...]]) -> bool:
    """Whether a static atom's argument slots are exactly those the generator was made from."""
    _, pos, others = gen
    return tuple(slots[:pos] + slots[pos + 1 :]) == others


class _StaticIndex:
    """Initial-state lookups: for a predicate, an argument position and the other arguments, the
    objects that complete a true atom."""

    def __init__(self, init: frozenset[Atom]) -> None:
        self._by_pred: dict[str, list[Atom]] = defaultdict(list)
        for atom in sorted(init):
            self._by_pred[atom[0]].append(atom)
        self._cache: dict[tuple[str, int], dict[tuple[str, ...], list[str]]] = {}

    def completions(self, pred: str, pos: int, others: tuple[str, ...]) -> list[str]:
        """Objects o such that pred(args) holds with o at argument `pos` and `others` elsewhere."""
        key = (pred, pos)
        table = self._cache.get(key)
        if table is None:
            table = defaultdict(list)
            for atom in self._by_pred[pred]:
                args = atom[1:]
                table[args[:pos] + args[pos + 1 :]].append(args[pos])
            self._cache[key] = table
        return table.get(others, [])


def _bindings(s: _Schema, domains: list[list[str]], init: frozenset[Atom], index: _StaticIndex) -> list[tuple[str, ...]]:
    """All value tuples (parameters, constants, predicates) over `domains` satisfying the static
    preconditions, binding the parameters in the schema's join order."""
    n = len(domains)
    if not s.static_ok:
        return []
    order = s.order
    if order == list(range(n)) and not any(s.static_checks) and not any(s.generators):
        fixed = tuple(s.fixed)  # no static literal over the parameters: every combination, in the same order
        return [combo + fixed for combo in itertools.product(*domains)]
    allowed = [set(d) for d in domains]
    values: list[str] = [""] * n + s.fixed
    out: list[tuple[str, ...]] = []

    def extend(k: int) -> None:
        """Bind the k-th parameter of the join order to each candidate in turn, pruning on the static literals."""
        if k == n:
            out.append(tuple(values))
            return
        i = order[k]
        gen = s.generators[i]
        if gen is None:
            candidates = domains[i]
        else:
            pred, pos, others = gen
            ok = allowed[i]
            candidates = [o for o in index.completions(pred, pos, tuple([values[j] for j in others])) if o in ok]
        checks = s.static_checks[k]
        for obj in candidates:
            values[i] = obj
            for t, positive in checks:
                if (t(values) in init) != positive:
                    break
            else:
                extend(k + 1)

    extend(0)
    return out


def _ground_literal(lit: Literal, binding: dict[str, str]) -> Literal:
    """The literal with its variables replaced by objects."""
    return Literal((lit.atom[0], *(binding.get(t, t) for t in lit.atom[1:])), lit.positive)


class _Conditional:
    """Grounds an action's conditional effects, simplified against the static facts and its own
    precondition, into unconditional effects and groups of effects sharing one condition."""

    def __init__(self, problem: Problem, statics: set[str], init: frozenset[Atom]) -> None:
        self.problem, self.statics, self.init = problem, statics, init

    def ground(
        self, effects: tuple[CondEffect, ...], binding: dict[str, str], pre_pos: frozenset[Atom], pre_neg: frozenset[Atom]
    ) -> tuple[set[Atom], set[Atom], dict[frozenset[Literal], tuple[set[Atom], set[Atom]]]]:
        """(always added, always deleted, {condition: (added, deleted)})."""
        add: set[Atom] = set()
        delete: set[Atom] = set()
        groups: dict[frozenset[Literal], tuple[set[Atom], set[Atom]]] = {}
        for effect in effects:
            names = [v.name for v in effect.variables]
            for objs in itertools.product(*(self.problem.objects_of(v.types) for v in effect.variables)):
                b = dict(binding, **dict(zip(names, objs, strict=True)))
                cond = self._simplify(effect.condition, b, pre_pos, pre_neg)
                if cond is None:
                    continue
                lit = _ground_literal(effect.literal, b)
                target_add, target_delete = (add, delete) if not cond else groups.setdefault(cond, (set(), set()))
                (target_add if lit.positive else target_delete).add(lit.atom)
        return add, delete, groups

    def _simplify(self, condition: tuple[Literal, ...], b: dict[str, str], pre_pos: frozenset[Atom], pre_neg: frozenset[Atom]) -> frozenset[Literal] | None:
        """The condition's literals left to decide in the state, or None when it can never hold."""
        left = []
        for lit in condition:
            g = _ground_literal(lit, b)
            if g.atom[0] in self.statics:
                if (g.atom in self.init) != g.positive:
                    return None
            elif g.atom in (pre_pos if g.positive else pre_neg):
                continue
            elif g.atom in (pre_neg if g.positive else pre_pos):
                return None
            else:
                left.append(g)
        return frozenset(left)


def _variants(
    name: str, pre_pos: frozenset[Atom], pre_neg: frozenset[Atom], add: set[Atom], delete: set[Atom], groups: dict[frozenset[Literal], tuple[set[Atom], set[Atom]]]
) -> Iterator[tuple[frozenset[Atom], frozenset[Atom], frozenset[Atom], frozenset[Atom]]]:
    """(pre_pos, pre_neg, add, delete) of each STRIPS variant: per condition group, either it holds
    and its effects happen, or one of its literals is false."""
    conds = list(groups.items())
    if math.prod(len(c) + 1 for c, _ in conds) > MAX_VARIANTS:
        raise PddlError(f"conditional effects of action {name!r} compile into more than {MAX_VARIANTS} variants")
    options = [[(cond, effects)] + [(frozenset([Literal(lit.atom, not lit.positive)]), None) for lit in cond] for cond, effects in conds]
    for choice in itertools.product(*options):
        pos, neg, a, d = set(pre_pos), set(pre_neg), set(add), set(delete)
        for lits, effects in choice:
            for lit in lits:
                (pos if lit.positive else neg).add(lit.atom)
            if effects is not None:
                a |= effects[0]
                d |= effects[1]
        if pos.isdisjoint(neg):
            yield frozenset(pos), frozenset(neg), frozenset(a), frozenset(d - a)


def instantiate(problem: Problem) -> GroundTask:
    """Ground every action variant; the initial state keeps the fluents and the atoms the goal mentions."""
    goal, goal_schemas = goal_literals(problem)
    schemas = strips_schemas(problem) + goal_schemas
    fluents = fluent_predicates(schemas)
    statics = (set(problem.domain.predicates) | {"="}) - fluents
    init = problem.init | frozenset(("=", o, o) for o in problem.objects)
    index = _StaticIndex(init)
    conditional = _Conditional(problem, statics, init)
    objects: dict[tuple[str, ...], list[str]] = {}
    actions: list[GroundAction] = []
    for schema in schemas:
        n = len(schema.parameters)
        domains: list[list[str]] = []
        for p in schema.parameters:
            if p.types not in objects:
                objects[p.types] = problem.objects_of(p.types)
            domains.append(objects[p.types])
        s = _Schema(schema, statics, init, list(map(len, domains)))
        bindings = _bindings(s, domains, init, index)
        if not bindings:
            continue
        t_pos, t_neg, t_add, t_delete = s.templates(statics)
        fixed_cost = problem.cost_of(schema.cost, {}) if not problem.metric or all(map(isinstance, schema.cost, itertools.repeat(int))) else None
        names = [p.name for p in schema.parameters] if schema.conditional or fixed_cost is None else []
        for values in bindings:
            shown = values[: schema.shown]
            binding = dict(zip(names, values[:n], strict=True)) if names else {}
            cost = fixed_cost if fixed_cost is not None else problem.cost_of(schema.cost, binding)
            each = itertools.repeat(values)
            pre_pos = frozenset(map(call, t_pos, each))
            pre_neg = frozenset(map(call, t_neg, each)) if t_neg else _EMPTY
            add = frozenset(map(call, t_add, each))
            delete = frozenset(map(call, t_delete, each))
            if not schema.conditional:
                actions.append(GroundAction(schema.name, shown, pre_pos, pre_neg, add, delete if add.isdisjoint(delete) else delete - add, cost))
                continue
            always_add, always_delete, groups = conditional.ground(schema.conditional, binding, pre_pos, pre_neg)
            for pos, neg, a, d in _variants(schema.name, pre_pos, pre_neg, always_add | add, always_delete | delete, groups):
                actions.append(GroundAction(schema.name, shown, pos, neg, a, d, cost))
    if goal is None:
        goal = (Literal((goal_schemas[0].add[0]), True),)
    goal_pos = frozenset(lit.atom for lit in goal if lit.positive)
    goal_neg = frozenset(lit.atom for lit in goal if not lit.positive)
    kept = {a for a in problem.init if a[0] in fluents} | (problem.init & (goal_pos | goal_neg))
    return GroundTask(frozenset(kept), goal_pos, goal_neg, tuple(actions))
