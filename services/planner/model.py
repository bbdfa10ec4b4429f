"""The lifted STRIPS task as parsed from PDDL: types, predicates, action schemas, objects, init, goal."""

from __future__ import annotations

from dataclasses import dataclass

Atom = tuple[str, ...]
"""A predicate name followed by its arguments (variables start with '?')."""


@dataclass(frozen=True, slots=True)
class Literal:
    """An atom that must hold (positive) or must not hold (negative)."""

    atom: Atom
    positive: bool


@dataclass(frozen=True, slots=True)
class Parameter:
    """An action parameter and the types it may take (more than one for `either`)."""

    name: str
    types: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class ActionSchema:
    """A STRIPS operator schema: typed parameters, literal preconditions, add and delete lists."""

    name: str
    parameters: tuple[Parameter, ...]
    precondition: tuple[Literal, ...]
    add: tuple[Atom, ...]
    delete: tuple[Atom, ...]
    line: int


@dataclass(frozen=True, slots=True)
class Domain:
    """A typed STRIPS domain; `supertype` maps each type to its parent ('object' is the root)."""

    name: str
    supertype: dict[str, str]
    constants: dict[str, str]
    predicates: dict[str, int]
    actions: tuple[ActionSchema, ...]

    def action(self, name: str) -> ActionSchema | None:
        """The schema called `name`, if any."""
        return next((a for a in self.actions if a.name == name), None)

    def is_subtype(self, sub: str, sup: str) -> bool:
        """Whether type `sub` is `sup` or one of its descendants."""
        while sub != sup:
            if sub not in self.supertype:
                return False
            sub = self.supertype[sub]
        return True


@dataclass(frozen=True, slots=True)
class Problem:
    """A problem over a domain: every object (domain constants included) with its type, init, goal."""

    name: str
    domain: Domain
    objects: dict[str, str]
    init: frozenset[Atom]
    goal: tuple[Literal, ...]

    def objects_of(self, types: tuple[str, ...]) -> list[str]:
        """Objects whose type is one of `types` or a subtype of one, in declaration order."""
        return [o for o, t in self.objects.items() if any(self.domain.is_subtype(t, s) for s in types)]
