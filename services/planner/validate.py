"""Check a plan against the lifted problem itself (types, precondition formulas, conditional and
quantified effects, goal, cost), independently of the normalisation, grounding and compilation
that produced it."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from services.planner.model import TRUE, ActionSchema, Atom, Formula, Junction, Literal, Not, Problem
from services.planner.sexpr import PddlError


class InvalidPlan(Exception):
    """A plan that does not solve its problem; the message names the first failing step."""


def holds(problem: Problem, f: Formula, state: set[Atom] | frozenset[Atom], binding: dict[str, str]) -> bool:
    """Whether a formula is true in a state under a binding of its free variables."""
    if isinstance(f, Literal):
        atom = tuple(map(binding.get, f.atom, f.atom))  # a predicate never starts with '?', so only terms change
        true = atom[1] == atom[2] if atom[0] == "=" else atom in state
        return true == f.positive
    if isinstance(f, Not):
        return not holds(problem, f.part, state, binding)
    if isinstance(f, Junction) and f.kind == "and":  # the common case, literals checked in place
        get = binding.get
        for part in f.parts:
            if isinstance(part, Literal):
                atom = tuple(map(get, part.atom, part.atom))
                if (atom[1] == atom[2] if atom[0] == "=" else atom in state) != part.positive:
                    return False
            elif not holds(problem, part, state, binding):
                return False
        return True
    if isinstance(f, Junction):
        test = all if f.kind == "and" else any
        return test(holds(problem, p, state, binding) for p in f.parts)
    names = [v.name for v in f.variables]
    bindings = (dict(binding, **dict(zip(names, objs, strict=True))) for objs in itertools.product(*(problem.objects_of(v.types) for v in f.variables)))
    test = all if f.kind == "forall" else any
    return test(holds(problem, f.body, state, b) for b in bindings)


def effects(problem: Problem, action: ActionSchema, state: set[Atom] | frozenset[Atom],
            binding: dict[str, str]) -> tuple[set[Atom], set[Atom]]:
    """The atoms a bound action adds and deletes in `state`: every quantified and conditional effect
    evaluated on the lifted PDDL, as its semantics say (conditions read the state before the action)."""
    add: set[Atom] = set()
    delete: set[Atom] = set()
    get = binding.get
    for effect in action.effects:
        if not effect.variables and effect.condition == TRUE:  # a plain STRIPS effect: no binding to extend
            lit = effect.literal
            (add if lit.positive else delete).add(tuple(map(get, lit.atom, lit.atom)))
            continue
        names = [v.name for v in effect.variables]
        for objs in itertools.product(*(problem.objects_of(v.types) for v in effect.variables)):
            b = dict(binding, **dict(zip(names, objs, strict=True)))
            if holds(problem, effect.condition, state, b):
                atom = (effect.literal.atom[0], *(b.get(t, t) for t in effect.literal.atom[1:]))
                (add if effect.literal.positive else delete).add(atom)
    return add, delete


def validate(problem: Problem, plan: Sequence[tuple[str, Sequence[str]]]) -> int:
    """The plan's cost (its length without a total-cost metric); InvalidPlan unless applying `plan`
    from the initial state reaches the goal."""
    domain = problem.domain
    schemas = {a.name: a for a in domain.actions}
    typed: dict[tuple[str, tuple[str, ...]], bool] = {}  # (an object's type, a parameter's types): whether it fits
    state: set[Atom] = set(problem.init)
    total = 0
    for step, (name, args) in enumerate(plan, start=1):
        schema = schemas.get(name)
        if schema is None:
            raise InvalidPlan(f"{_step(step, name, args)}: unknown action")
        if len(args) != len(schema.parameters):
            raise InvalidPlan(f"{_step(step, name, args)}: takes {len(schema.parameters)} arguments")
        binding: dict[str, str] = {}
        for param, arg in zip(schema.parameters, args, strict=True):
            kind = problem.objects.get(arg)
            fits = typed.get((kind, param.types)) if kind is not None else False
            if fits is None and kind is not None:
                fits = typed[(kind, param.types)] = any(domain.is_subtype(kind, t) for t in param.types)
            if not fits:
                raise InvalidPlan(f"{_step(step, name, args)}: {arg!r} is not of type {' or '.join(param.types)}")
            binding[param.name] = arg
        if not holds(problem, schema.precondition, state, binding):
            raise InvalidPlan(f"{_step(step, name, args)}: precondition fails")
        add, delete = effects(problem, schema, state, binding)
        state.difference_update(delete)
        state.update(add)
        try:
            total += problem.cost_of(schema.cost, binding)
        except PddlError as exc:
            raise InvalidPlan(f"{_step(step, name, args)}: {exc}") from exc
    if not holds(problem, problem.goal, state, {}):
        raise InvalidPlan("the goal does not hold at the end")
    return total


def _step(step: int, name: str, args: Sequence[str]) -> str:
    """A plan step as an error names it: 'step N (name args...)'."""
    return f"step {step} ({name} {' '.join(args)})"
