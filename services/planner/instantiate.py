"""Instantiate a lifted problem into ground actions, keeping only bindings that satisfy the static
preconditions (those no action changes), which are then dropped from the actions.

Bindings are enumerated parameter by parameter; a static atom whose other arguments are already
bound proposes the candidates for the next parameter from an index of the initial state."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from operator import itemgetter

from services.planner.model import ActionSchema, Atom, Problem


@dataclass(slots=True)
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

Template = Callable[[Sequence[str]], Atom]
"""An atom as a getter over a binding's value tuple [parameter values..., constants..., predicates...]."""


def fluent_predicates(problem: Problem) -> set[str]:
    """Predicates some action adds or deletes."""
    return {atom[0] for a in problem.domain.actions for atom in a.add + a.delete}


class _Schema:
    """An action schema with its atoms as templates over [parameter values..., constants..., predicates...]."""

    def __init__(self, schema: ActionSchema, statics: set[str], init: frozenset[Atom]) -> None:
        self.schema = schema
        names = [p.name for p in schema.parameters]
        atoms = [lit.atom for lit in schema.precondition] + list(schema.add + schema.delete)
        constants = sorted({t for atom in atoms for t in atom[1:] if not t.startswith("?")})
        predicates = sorted({atom[0] for atom in atoms})
        self.fixed = constants + predicates
        slot = {n: i for i, n in enumerate(names)}
        slot.update((c, len(names) + i) for i, c in enumerate(constants))
        pred_slot = {p: len(names) + len(constants) + i for i, p in enumerate(predicates)}

        def template(atom: Atom) -> Template:
            """The atom as a getter (a zero-arity atom is a one-item slice, so values must be a tuple)."""
            p = pred_slot[atom[0]]
            return itemgetter(p, *[slot[t] for t in atom[1:]]) if len(atom) > 1 else itemgetter(slice(p, p + 1))

        n = len(names)
        self.static_ok = True
        self.static_checks: list[list[tuple[Template, bool]]] = [[] for _ in range(n)]
        self.generators: list[tuple[str, int, tuple[int, ...]] | None] = [None] * n
        self.pre_pos: list[Template] = []
        self.pre_neg: list[Template] = []
        for lit in schema.precondition:
            if lit.atom[0] not in statics:
                (self.pre_pos if lit.positive else self.pre_neg).append(template(lit.atom))
                continue
            slots = [slot[t] for t in lit.atom[1:]]
            params = [i for i in slots if i < n]
            if not params:
                self.static_ok &= (lit.atom in init) == lit.positive
                continue
            i = max(params)
            if lit.positive and self.generators[i] is None and slots.count(i) == 1:
                pos = slots.index(i)
                self.generators[i] = (lit.atom[0], pos, tuple(slots[:pos] + slots[pos + 1 :]))
            else:
                self.static_checks[i].append((template(lit.atom), lit.positive))
        self.add = [template(a) for a in schema.add]
        self.delete = [template(a) for a in schema.delete]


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
    """All value tuples (parameters, constants, predicates) over `domains` satisfying the static preconditions."""
    n = len(domains)
    allowed = [set(d) for d in domains]
    values: list[str] = [""] * n + s.fixed
    out: list[tuple[str, ...]] = []

    def extend(i: int) -> None:
        """Bind parameter i to each candidate in turn, pruning on the static literals."""
        if i == n:
            out.append(tuple(values))
            return
        gen = s.generators[i]
        if gen is None:
            candidates = domains[i]
        else:
            pred, pos, others = gen
            ok = allowed[i]
            candidates = [o for o in index.completions(pred, pos, tuple([values[j] for j in others])) if o in ok]
        checks = s.static_checks[i]
        for obj in candidates:
            values[i] = obj
            for t, positive in checks:
                if (t(values) in init) != positive:
                    break
            else:
                extend(i + 1)

    if s.static_ok:
        extend(0)
    return out


def instantiate(problem: Problem) -> GroundTask:
    """Ground every action schema; the initial state keeps the fluents and the atoms the goal mentions."""
    fluents = fluent_predicates(problem)
    statics = set(problem.domain.predicates) - fluents
    index = _StaticIndex(problem.init)
    objects: dict[tuple[str, ...], list[str]] = {}
    actions: list[GroundAction] = []
    for schema in problem.domain.actions:
        s = _Schema(schema, statics, problem.init)
        n = len(schema.parameters)
        for p in schema.parameters:
            if p.types not in objects:
                objects[p.types] = problem.objects_of(p.types)
        domains = [objects[p.types] for p in schema.parameters]
        for values in _bindings(s, domains, problem.init, index):
            add = frozenset([t(values) for t in s.add])
            delete = frozenset([t(values) for t in s.delete])
            actions.append(
                GroundAction(
                    schema.name,
                    values[:n],
                    frozenset([t(values) for t in s.pre_pos]),
                    frozenset([t(values) for t in s.pre_neg]) if s.pre_neg else _EMPTY,
                    add,
                    delete if add.isdisjoint(delete) else delete - add,
                )
            )
    goal_pos = frozenset(lit.atom for lit in problem.goal if lit.positive)
    goal_neg = frozenset(lit.atom for lit in problem.goal if not lit.positive)
    kept = {a for a in problem.init if a[0] in fluents} | (problem.init & (goal_pos | goal_neg))
    return GroundTask(frozenset(kept), goal_pos, goal_neg, tuple(actions))
