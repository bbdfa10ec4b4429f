"""The lifted task as parsed from PDDL: types, predicates, action schemas whose preconditions and
effects may use ADL (or, imply, forall, exists, when, equality) and action costs; objects, init, goal."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, NamedTuple
from typing import Literal as Kind

from services.planner.sexpr import PddlError

Atom = tuple[str, ...]
"""A predicate name followed by its arguments (variables start with '?'); '=' is equality."""
EMPTY: Mapping[Any, int] = MappingProxyType({})
"""The read-only empty default of a domain's functions and a problem's values."""


class Literal(NamedTuple):
    """An atom that must hold (positive) or must not hold (negative)."""

    atom: Atom
    positive: bool


class Parameter(NamedTuple):
    """An action parameter or quantified variable and the types it may take (more than one for `either`)."""

    name: str
    types: tuple[str, ...]


class Junction(NamedTuple):
    """`(and ...)` or `(or ...)` of formulas; an empty `and` is true, an empty `or` false."""

    kind: Kind["and", "or"]
    parts: tuple[Formula, ...]


class Not(NamedTuple):
    """The negation of a formula that is not an atom (a negated atom is a negative Literal)."""

    part: Formula


class Quantified(NamedTuple):
    """`(forall (vars) body)` or `(exists (vars) body)` over the problem's objects of the vars' types."""

    kind: Kind["forall", "exists"]
    variables: tuple[Parameter, ...]
    body: Formula


Formula = Literal | Junction | Not | Quantified
TRUE = Junction("and", ())

CostTerm = int | Atom
"""What `(increase (total-cost) X)` adds: a constant, or a static function term such as (road-length ?a ?b)."""


class Effect(NamedTuple):
    """One literal an action adds (positive) or deletes, for every binding of `variables` (forall)
    under which `condition` (when) holds in the state the action is applied to."""

    variables: tuple[Parameter, ...]
    condition: Formula
    literal: Literal


class ActionSchema(NamedTuple):
    """An operator schema: typed parameters, a precondition formula, effects, and its cost terms."""

    name: str
    parameters: tuple[Parameter, ...]
    precondition: Formula
    effects: tuple[Effect, ...]
    cost: tuple[CostTerm, ...]


class Domain(NamedTuple):
    """A typed domain; `supertype` maps each type to its parent ('object' is the root); `functions`
    are the static numeric functions action costs may read, with their arity."""

    name: str
    supertype: dict[str, str]
    constants: dict[str, str]
    predicates: dict[str, int]
    actions: tuple[ActionSchema, ...]
    functions: Mapping[str, int] = EMPTY

    def is_subtype(self, sub: str, sup: str) -> bool:
        """Whether type `sub` is `sup` or one of its descendants."""
        while sub != sup:
            if sub not in self.supertype:
                return False
            sub = self.supertype[sub]
        return True


class Problem(NamedTuple):
    """A problem over a domain: every object (domain constants included) with its type, init, goal;
    `values` of the static functions, and whether the metric asks to minimise total-cost (else every
    action costs 1)."""

    name: str
    domain: Domain
    objects: dict[str, str]
    init: frozenset[Atom]
    goal: Formula
    values: Mapping[Atom, int] = EMPTY
    metric: bool = False

    def objects_of(self, types: tuple[str, ...]) -> list[str]:
        """Objects whose type is one of `types` or a subtype of one, in declaration order."""
        return [o for o, t in self.objects.items() if any(self.domain.is_subtype(t, s) for s in types)]

    def cost_of(self, terms: tuple[CostTerm, ...], binding: dict[str, str]) -> int:
        """The cost of an action under a binding: 1 without a metric, else the sum of its terms."""
        if not self.metric:
            return 1
        total = 0
        for term in terms:
            if isinstance(term, int):
                total += term
            else:
                ground = (term[0], *(binding.get(t, t) for t in term[1:]))
                if ground not in self.values:
                    raise PddlError(f"no value for ({' '.join(ground)}) in ':init'")
                total += self.values[ground]
        return total
