"""Instantiate a lifted problem into ground actions, keeping only bindings that satisfy the static
preconditions (those no action changes), which are then dropped from the actions.

Bindings are enumerated parameter by parameter; a static atom whose other arguments are already
bound proposes the candidates for the next parameter from an index of the initial state."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from services.planner.model import ActionSchema, Atom, Problem


@dataclass(frozen=True, slots=True)
class GroundAction:
    """One action instance over fluent atoms; `delete` excludes what `add` re-adds (add wins)."""

    name: str
    args: tuple[str, ...]
    pre_pos: frozenset[Atom]
    pre_neg: frozenset[Atom]
    add: frozenset[Atom]
    delete: frozenset[Atom]


@dataclass(frozen=True, slots=True)
class GroundTask:
    """A ground STRIPS task with negative preconditions; static atoms are already compiled away."""

    init: frozenset[Atom]
    goal_pos: frozenset[Atom]
    goal_neg: frozenset[Atom]
    actions: tuple[GroundAction, ...]


_EMPTY: frozenset[Atom] = frozenset()

Template = tuple[str, tuple[int, ...]]
"""An atom as its predicate and, per argument, an index into the binding's value list."""


def fluent_predicates(problem: Problem) -> set[str]:
    """Predicates some action adds or deletes."""
    return {atom[0] for a in problem.domain.actions for atom in a.add + a.delete}


class _Schema:
    """An action schema with its atoms as templates over [parameter values..., constants...]."""

    def __init__(self, schema: ActionSchema, statics: set[str]) -> None:
        self.schema = schema
        names = [p.name for p in schema.parameters]
        atoms = [lit.atom for lit in schema.precondition] + list(schema.add + schema.delete)
        constants = sorted({t for atom in atoms for t in atom[1:] if not t.startswith("?")})
        self.constants = constants
        slot = {n: i for i, n in enumerate(names + constants)}

        def template(atom: Atom) -> Template:
            """The atom as a template."""
            return atom[0], tuple(slot[t] for t in atom[1:])

        n = len(names)
        self.static_checks: list[list[tuple[Template, bool]]] = [[] for _ in range(n + 1)]
        self.pre_pos: list[Template] = []
        self.pre_neg: list[Template] = []
        for lit in schema.precondition:
            t = template(lit.atom)
            if lit.atom[0] in statics:
                params = [i for i in t[1] if i < n]
                self.static_checks[max(params) + 1 if params else 0].append((t, lit.positive))
            else:
                (self.pre_pos if lit.positive else self.pre_neg).append(t)
        self.add = [template(a) for a in schema.add]
        self.delete = [template(a) for a in schema.delete]
        self.generators: list[tuple[Template, int] | None] = [None] * n
        for i in range(n):
            for t, positive in self.static_checks[i + 1]:
                if positive and t[1].count(i) == 1:
                    self.generators[i] = (t, t[1].index(i))
                    break


def _ground(t: Template, values: list[str]) -> Atom:
    """Instantiate a template under a value list."""
    pred, slots = t
    if len(slots) == 1:
        return (pred, values[slots[0]])
    return (pred, *[values[i] for i in slots])


class _StaticIndex:
    """Initial-state lookups: for a predicate, an argument position and the other arguments, the
    objects that complete a true atom."""

    def __init__(self, init: frozenset[Atom]) -> None:
        self._init = init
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


def _bindings(s: _Schema, problem: Problem, index: _StaticIndex) -> list[list[str]]:
    """All type-correct value lists (parameters then constants) satisfying the static preconditions."""
    params = s.schema.parameters
    n = len(params)
    domains = [problem.objects_of(p.types) for p in params]
    allowed = [set(d) for d in domains]
    init = problem.init
    values: list[str] = [""] * n + s.constants
    out: list[list[str]] = []

    def extend(i: int) -> None:
        """Bind parameter i to each candidate in turn, pruning on the static literals."""
        if i == n:
            out.append(list(values))
            return
        gen = s.generators[i]
        if gen is None:
            candidates = domains[i]
        else:
            (pred, slots), pos = gen
            others = tuple(values[j] for k, j in enumerate(slots) if k != pos)
            candidates = [o for o in index.completions(pred, pos, others) if o in allowed[i]]
        for obj in candidates:
            values[i] = obj
            if all((_ground(t, values) in init) == positive for t, positive in s.static_checks[i + 1]):
                extend(i + 1)

    if all((_ground(t, values) in init) == positive for t, positive in s.static_checks[0]):
        extend(0)
    return out


def instantiate(problem: Problem) -> GroundTask:
    """Ground every action schema; the initial state keeps the fluents and the atoms the goal mentions."""
    fluents = fluent_predicates(problem)
    statics = set(problem.domain.predicates) - fluents
    index = _StaticIndex(problem.init)
    actions: list[GroundAction] = []
    for schema in problem.domain.actions:
        s = _Schema(schema, statics)
        n = len(schema.parameters)
        for values in _bindings(s, problem, index):
            add = frozenset([_ground(t, values) for t in s.add])
            delete = frozenset([_ground(t, values) for t in s.delete])
            actions.append(
                GroundAction(
                    schema.name,
                    tuple(values[:n]),
                    frozenset([_ground(t, values) for t in s.pre_pos]),
                    frozenset([_ground(t, values) for t in s.pre_neg]) if s.pre_neg else _EMPTY,
                    add,
                    delete if add.isdisjoint(delete) else delete - add,
                )
            )
    goal_pos = frozenset(lit.atom for lit in problem.goal if lit.positive)
    goal_neg = frozenset(lit.atom for lit in problem.goal if not lit.positive)
    kept = {a for a in problem.init if a[0] in fluents} | (problem.init & (goal_pos | goal_neg))
    return GroundTask(frozenset(kept), goal_pos, goal_neg, tuple(actions))
