"""Check a plan against the lifted problem itself (types, preconditions, effects, goal), independently
of the grounding and compilation that produced it."""

from __future__ import annotations

from collections.abc import Sequence

from services.planner.model import Atom, Problem


class InvalidPlan(Exception):
    """A plan that does not solve its problem; the message names the first failing step."""


def validate(problem: Problem, plan: Sequence[tuple[str, Sequence[str]]]) -> None:
    """Raise InvalidPlan unless applying `plan` from the initial state reaches the goal."""
    domain = problem.domain
    state: set[Atom] = set(problem.init)
    for step, (name, args) in enumerate(plan, start=1):
        schema = domain.action(name)
        where = f"step {step} ({name} {' '.join(args)})"
        if schema is None:
            raise InvalidPlan(f"{where}: unknown action")
        if len(args) != len(schema.parameters):
            raise InvalidPlan(f"{where}: takes {len(schema.parameters)} arguments")
        binding: dict[str, str] = {}
        for param, arg in zip(schema.parameters, args, strict=True):
            kind = problem.objects.get(arg)
            if kind is None or not any(domain.is_subtype(kind, t) for t in param.types):
                raise InvalidPlan(f"{where}: {arg!r} is not of type {' or '.join(param.types)}")
            binding[param.name] = arg

        def bind(atom: Atom) -> Atom:
            """The atom under this step's binding."""
            return (atom[0], *(binding.get(t, t) for t in atom[1:]))  # noqa: B023 - used within this iteration

        for lit in schema.precondition:
            if (bind(lit.atom) in state) != lit.positive:
                raise InvalidPlan(f"{where}: precondition {'' if lit.positive else 'not '}{bind(lit.atom)} fails")
        state.difference_update(bind(a) for a in schema.delete)
        state.update(bind(a) for a in schema.add)
    for lit in problem.goal:
        if (lit.atom in state) != lit.positive:
            raise InvalidPlan(f"goal {'' if lit.positive else 'not '}{lit.atom} does not hold at the end")
