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
from collections.abc import Callable, Iterable, Iterator, Sequence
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


class Part(NamedTuple):
    """One list of a schema's atoms (fluent preconditions, adds or deletes): the atoms with a
    parameter as getters over a binding's values, the constant ones as they are."""

    getters: list[Template]
    constants: list[Atom]

    def ground(self, values: tuple[str, ...]) -> Iterator[Atom]:
        """The list's atoms under one binding's values."""
        return itertools.chain(self.constants, map(call, self.getters, itertools.repeat(values)))


class _Schema:
    """An action schema with its atoms that mention a parameter as templates over [parameter values...,
    constants..., predicates...], and the order its parameters are bound in: each next one proposed by
    a static atom whose other parameters are bound already where one exists (a join order, as classical
    translators use), else the one with the fewest objects."""

    def __init__(self, schema: StripsSchema, statics: set[str], init: frozenset[Atom], sizes: list[int]) -> None:
        # Plain loops rather than comprehensions: this runs once per schema, where each
        # comprehension's own call costs more than its few items (airport has ~40 schemas a task).
        self.schema = schema
        n = len(schema.parameters)
        slot: dict[str, int] = {}
        for p in schema.parameters:
            slot[p.name] = len(slot)
        params = frozenset(slot)
        fixed: list[str] = []
        atoms = [lit.atom for lit in schema.precondition]
        atoms += schema.add
        atoms += schema.delete
        for atom in atoms:
            if params.isdisjoint(atom):  # a constant atom needs no slots
                continue
            for t in atom:
                if t not in slot:
                    slot[t] = n + len(fixed)
                    fixed.append(t)
        self.fixed = fixed
        self._slot = slot
        self._params = params
        self.static_ok = True
        static: list[tuple[Literal, list[int]]] = []
        for lit in schema.precondition:
            if lit.atom[0] in statics:
                if params.isdisjoint(lit.atom):
                    if (lit.atom in init) != lit.positive:
                        self.static_ok = False
                else:
                    static.append((lit, list(map(slot.__getitem__, lit.atom[1:]))))
        self.static_checks: list[list[tuple[Template, bool]]] = [[] for _ in range(n)]
        self.generators: list[tuple[str, int, tuple[int, ...]] | None] = [None] * n
        by_size = sorted(range(n), key=sizes.__getitem__)
        if not static:
            self.order = by_size
            return
        self.order = []
        if not self.static_ok:
            return
        proposers = [(lit.atom[0], slots, {i for i in slots if i < n}) for lit, slots in static if lit.positive]
        bound: set[int] = set()
        order = self.order
        while len(order) < n:
            pick = -1
            for pred, slots, mine in proposers:
                free = mine - bound
                if len(free) == 1:
                    (i,) = free
                    if slots.count(i) == 1:
                        pick = i
                        pos = slots.index(i)
                        self.generators[i] = (pred, pos, tuple(slots[:pos] + slots[pos + 1 :]))
                        break
            if pick < 0:
                for i in by_size:
                    if i not in bound:
                        pick = i
                        break
            order.append(pick)
            bound.add(pick)
        position = {p: k for k, p in enumerate(order)}
        for lit, slots in static:
            last = max(position[i] for i in slots if i < n)
            gen = self.generators[order[last]]
            if gen is not None and lit.positive and gen[0] == lit.atom[0] and len(slots) == len(gen[2]) + 1 and _is_generator(slots, gen):
                continue
            self.static_checks[last].append((self.template(lit.atom), lit.positive))

    def template(self, atom: Atom) -> Template:
        """An atom that mentions a parameter as a getter over a binding's values."""
        return itemgetter(*map(self._slot.__getitem__, atom))

    def part(self, atoms: Iterable[Atom]) -> Part:
        """Atoms as getters where they mention a parameter, else as they are."""
        getters: list[Template] = []
        constants: list[Atom] = []
        params, slot = self._params, self._slot
        for atom in atoms:
            if params.isdisjoint(atom):
                constants.append(atom)
            else:
                getters.append(itemgetter(*map(slot.__getitem__, atom)))
        return Part(getters, constants)

    def templates(self, statics: set[str]) -> tuple[Part, Part, Part, Part]:
        """The fluent preconditions (positive, negative), adds and deletes; built only for schemas
        that have bindings."""
        pos: list[Atom] = []
        neg: list[Atom] = []
        for lit in self.schema.precondition:
            if lit.atom[0] not in statics:
                (pos if lit.positive else neg).append(lit.atom)
        return self.part(pos), self.part(neg), self.part(self.schema.add), self.part(self.schema.delete)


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


def typed_objects(problem: Problem) -> dict[str, list[str]]:
    """Every type's objects, its subtypes' included, in declaration order: one walk up each
    object's ancestry instead of a subtype test per object and type."""
    table: dict[str, list[str]] = {}
    supertype = problem.domain.supertype
    for o, t in problem.objects.items():
        table.setdefault(t, []).append(o)
        while t in supertype:
            t = supertype[t]
            table.setdefault(t, []).append(o)
    return table


class Lifted(NamedTuple):
    """A problem made ready to ground: its STRIPS schemas (the goal action's last), the goal's
    literals (None when it needs the goal action), which predicates are fluent and which static,
    the initial state with equality, its index, and the objects of each parameter's types."""

    problem: Problem
    goal: tuple[Literal, ...] | None
    goal_schemas: list[StripsSchema]
    schemas: list[StripsSchema]
    fluents: set[str]
    statics: set[str]
    init: frozenset[Atom]
    static_index: _StaticIndex
    objects: dict[tuple[str, ...], list[str]]

    def bound(self) -> Iterator[tuple[StripsSchema, _Schema, list[tuple[str, ...]]]]:
        """Each schema with bindings satisfying its static preconditions, and those bindings."""
        problem, objects, statics, init, index = self.problem, self.objects, self.statics, self.init, self.static_index
        for schema in self.schemas:
            domains: list[list[str]] = []
            for p in schema.parameters:
                if p.types not in objects:
                    objects[p.types] = problem.objects_of(p.types)
                domains.append(objects[p.types])
            s = _Schema(schema, statics, init, list(map(len, domains)))
            bindings = _bindings(s, domains, init, index)
            if bindings:
                yield schema, s, bindings

    def fixed_cost(self, schema: StripsSchema) -> int | None:
        """The cost every binding of a schema has, None when it depends on the binding."""
        problem = self.problem
        return problem.cost_of(schema.cost, {}) if not problem.metric or all(map(isinstance, schema.cost, itertools.repeat(int))) else None


def lift(problem: Problem) -> Lifted:
    """The problem's STRIPS schemas and what grounding them needs."""
    goal, goal_schemas = goal_literals(problem)
    schemas = strips_schemas(problem) + goal_schemas
    fluents = fluent_predicates(schemas)
    statics = (set(problem.domain.predicates) | {"="}) - fluents
    init = problem.init | frozenset(("=", o, o) for o in problem.objects)
    objects: dict[tuple[str, ...], list[str]] = {(t,): os for t, os in typed_objects(problem).items()}
    return Lifted(problem, goal, goal_schemas, schemas, fluents, statics, init, _StaticIndex(init), objects)


def instantiate(problem: Problem, lifted: Lifted | None = None) -> GroundTask:
    """Ground every action variant; the initial state keeps the fluents and the atoms the goal mentions."""
    if lifted is None:
        lifted = lift(problem)
    statics, init = lifted.statics, lifted.init
    conditional = _Conditional(problem, statics, init)
    actions: list[GroundAction] = []
    for schema, s, bindings in lifted.bound():
        n = len(schema.parameters)
        t_pos, t_neg, t_add, t_delete = s.templates(statics)
        has_neg = bool(t_neg.getters or t_neg.constants)
        fixed_cost = lifted.fixed_cost(schema)
        names = [p.name for p in schema.parameters] if schema.conditional or fixed_cost is None else []
        for values in bindings:
            shown = values[: schema.shown]
            binding = dict(zip(names, values[:n], strict=True)) if names else {}
            cost = fixed_cost if fixed_cost is not None else problem.cost_of(schema.cost, binding)
            pre_pos = frozenset(t_pos.ground(values))
            pre_neg = frozenset(t_neg.ground(values)) if has_neg else _EMPTY
            add = frozenset(t_add.ground(values))
            delete = frozenset(t_delete.ground(values))
            if not schema.conditional:
                actions.append(GroundAction(schema.name, shown, pre_pos, pre_neg, add, delete if add.isdisjoint(delete) else delete - add, cost))
                continue
            always_add, always_delete, groups = conditional.ground(schema.conditional, binding, pre_pos, pre_neg)
            for pos, neg, a, d in _variants(schema.name, pre_pos, pre_neg, always_add | add, always_delete | delete, groups):
                actions.append(GroundAction(schema.name, shown, pos, neg, a, d, cost))
    goal = lifted.goal
    if goal is None:
        goal = (Literal((lifted.goal_schemas[0].add[0]), True),)
    goal_pos = frozenset(lit.atom for lit in goal if lit.positive)
    goal_neg = frozenset(lit.atom for lit in goal if not lit.positive)
    kept = {a for a in problem.init if a[0] in lifted.fluents} | (problem.init & (goal_pos | goal_neg))
    return GroundTask(frozenset(kept), goal_pos, goal_neg, tuple(actions))
