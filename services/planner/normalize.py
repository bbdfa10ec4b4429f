"""Compile the ADL parts of a lifted task away, as classical translators do, so grounding and
search only see STRIPS with negative literals: forall over the problem's objects becomes a
conjunction, the precondition goes to disjunctive normal form with one action variant per
disjunct, exists becomes extra parameters of the variant, and effect conditions become literal
conjunctions (the conditional effects themselves are compiled per ground action, in instantiate)."""

from __future__ import annotations

import itertools
from typing import NamedTuple

from services.planner.model import Atom, CostTerm, Formula, Junction, Literal, Not, Parameter, Problem
from services.planner.sexpr import PddlError

MAX_DISJUNCTS = 4096
"""More disjuncts than this in one precondition, goal or effect condition is refused: the
compilation would be too large to search quickly."""
GOAL_ACTION = "#goal"
"""The name of the action a goal that is not a conjunction of literals compiles into ('#' cannot
appear in a PDDL name, so it cannot clash); it is dropped from the plan."""


class CondEffect(NamedTuple):
    """A literal effect for every binding of `variables` under which the literals `condition` hold."""

    variables: tuple[Parameter, ...]
    condition: tuple[Literal, ...]
    literal: Literal


class StripsSchema(NamedTuple):
    """One STRIPS variant of an action: the first `shown` parameters are the action's own (what a
    plan step prints), the rest come from existential quantifiers."""

    name: str
    parameters: tuple[Parameter, ...]
    shown: int
    precondition: tuple[Literal, ...]
    add: tuple[Atom, ...]
    delete: tuple[Atom, ...]
    conditional: tuple[CondEffect, ...]
    cost: tuple[CostTerm, ...]


Disjunct = tuple[tuple[Parameter, ...], tuple[Literal, ...]]
"""Existential variables and a conjunction of literals."""


class _Compiler:
    """Substitutes, pushes negations inwards and expands quantifiers over one problem's objects."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.fresh = itertools.count()

    def dnf(self, f: Formula, binding: dict[str, str], positive: bool = True) -> list[Disjunct]:
        """The formula (negated when not `positive`) under `binding` as a disjunction of conjunctions."""
        if isinstance(f, Literal):
            atom = (f.atom[0], *(binding.get(t, t) for t in f.atom[1:]))
            return [((), (Literal(atom, f.positive == positive),))]
        if isinstance(f, Not):
            return self.dnf(f.part, binding, not positive)
        if isinstance(f, Junction):
            conjunctive = (f.kind == "and") == positive
            parts = [self.dnf(p, binding, positive) for p in f.parts]
            if not conjunctive:
                return self._limit([d for part in parts for d in part])
            out: list[Disjunct] = [((), ())]
            for part in parts:
                out = self._limit([(v1 + v2, l1 + l2) for v1, l1 in out for v2, l2 in part])
            return out
        universal = (f.kind == "forall") == positive
        if universal:
            choices = [self.problem.objects_of(v.types) for v in f.variables]
            names = [v.name for v in f.variables]
            expanded = [dict(binding, **dict(zip(names, objs, strict=True))) for objs in itertools.product(*choices)]
            return self._forall(f.body, expanded, positive)
        renamed = tuple(Parameter(f"{v.name}#{next(self.fresh)}", v.types) for v in f.variables)
        inner = dict(binding, **{v.name: r.name for v, r in zip(f.variables, renamed, strict=True)})
        return [(renamed + vs, lits) for vs, lits in self.dnf(f.body, inner, positive)]

    def _forall(self, body: Formula, bindings: list[dict[str, str]], positive: bool) -> list[Disjunct]:
        """A conjunction of `body` under each binding (a universally quantified formula expanded)."""
        out: list[Disjunct] = [((), ())]
        for b in bindings:
            part = self.dnf(body, b, positive)
            out = self._limit([(v1 + v2, l1 + l2) for v1, l1 in out for v2, l2 in part])
        return out

    @staticmethod
    def _limit(disjuncts: list[Disjunct]) -> list[Disjunct]:
        """Drop contradictory conjunctions; refuse a compilation that grows too large."""
        kept = [d for d in disjuncts if not _contradictory(d[1])]
        if len(kept) > MAX_DISJUNCTS:
            raise PddlError(f"formula too large to compile: more than {MAX_DISJUNCTS} disjuncts")
        return kept


def _contradictory(literals: tuple[Literal, ...]) -> bool:
    """Whether a conjunction holds an atom both positively and negatively, or a false equality."""
    pos = {lit.atom for lit in literals if lit.positive}
    for lit in literals:
        atom = lit.atom
        if atom[0] == "=" and not atom[1].startswith("?") and not atom[2].startswith("?") and (atom[1] == atom[2]) != lit.positive:
            return True
        if not lit.positive and atom in pos:
            return True
    return False


def _dedupe(literals: tuple[Literal, ...]) -> tuple[Literal, ...]:
    """The literals without repeats, in their first order; equalities known to hold dropped."""
    return tuple(dict.fromkeys(lit for lit in literals if not _true_equality(lit)))


def _true_equality(lit: Literal) -> bool:
    """Whether a literal is an equality that holds whatever the binding."""
    _, *args = lit.atom
    if lit.atom[0] != "=":
        return False
    if args[0] == args[1]:
        return lit.positive
    return not lit.positive and not args[0].startswith("?") and not args[1].startswith("?")


def _literals(f: Formula) -> tuple[Literal, ...] | None:
    """The literals of a formula that is a literal or an `and` of literals, else None (the STRIPS
    fast path: no normal form needed)."""
    if isinstance(f, Literal):
        return (f,)
    if isinstance(f, Junction) and f.kind == "and" and all(isinstance(p, Literal) for p in f.parts):
        return f.parts  # type: ignore[return-value]
    return None


def strips_schemas(problem: Problem) -> list[StripsSchema]:
    """Every action of the problem's domain as STRIPS variants, plus the goal action when the goal
    is not a conjunction of literals."""
    compiler = _Compiler(problem)
    out: list[StripsSchema] = []
    for action in problem.domain.actions:
        add: list[Atom] = []
        delete: list[Atom] = []
        conditional: list[CondEffect] = []
        for effect in action.effects:
            if not effect.variables and isinstance(effect.condition, Junction) and not effect.condition.parts:
                (add if effect.literal.positive else delete).append(effect.literal.atom)
                continue
            for extra, cond in compiler.dnf(effect.condition, {}):
                variables = effect.variables + extra
                if not variables and not cond:
                    (add if effect.literal.positive else delete).append(effect.literal.atom)
                else:
                    conditional.append(CondEffect(variables, _dedupe(cond), effect.literal))
        plain = _literals(action.precondition)
        if plain is not None and not any(lit.atom[0] == "=" for lit in plain):
            out.append(StripsSchema(action.name, action.parameters, len(action.parameters), tuple(dict.fromkeys(plain)), tuple(add), tuple(delete), tuple(conditional), action.cost))
            continue
        for extra, pre in compiler.dnf(action.precondition, {}):
            params = action.parameters + extra
            out.append(StripsSchema(action.name, params, len(action.parameters), _dedupe(pre), tuple(add), tuple(delete), tuple(conditional), action.cost))
    return out


def goal_literals(problem: Problem) -> tuple[tuple[Literal, ...] | None, list[StripsSchema]]:
    """The goal as literals, or (None, the goal action's variants adding (#goal)) when it needs
    disjunction or existential variables."""
    plain = _literals(problem.goal)
    if plain is not None and all(lit.positive and lit.atom[0] != "=" for lit in plain):  # atoms only: no normal form to build
        return tuple(dict.fromkeys(plain)), []
    disjuncts = _Compiler(problem).dnf(problem.goal, {})
    if len(disjuncts) == 1 and not disjuncts[0][0] and not any(lit.atom[0] == "=" for lit in disjuncts[0][1]):
        return _dedupe(disjuncts[0][1]), []
    return None, [StripsSchema(GOAL_ACTION, vs, 0, _dedupe(lits), ((GOAL_ACTION,),), (), (), ()) for vs, lits in disjuncts]
