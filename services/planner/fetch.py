"""The fetch task: build the problem from the KB's facts, plan it trying the candidate workspaces
in the KB's likelihood order, and present the plan in the thesis's notation with its mental
(grounding) actions (Fig. 6.2)."""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from pathlib import Path

from services.planner.model import Domain, Literal, Problem
from services.planner.parser import parse_domain
from services.planner.planner import Plan, SearchName, solve
from services.planner.search import GoalUnreachable, Limits
from services.planner.sexpr import read_file
from shared.errors import DomainError
from shared.messages.errors import ErrorCode

DOMAIN_FILE = Path(__file__).parent / "domains" / "fetch" / "domain.pddl"
TASKS = ("fetch",)


class BadFacts(DomainError):
    """The facts are not in the fetch domain's vocabulary (unknown type, predicate or object)."""


class UnknownObject(DomainError, LookupError):
    """The object to fetch is not an item the facts know."""

    code: ErrorCode = "not_found"


@dataclass(frozen=True, slots=True)
class FetchPlan:
    """A validated fetch plan and the candidate workspace it searches ('' when it searches none)."""

    plan: Plan
    workspace: str


@functools.cache
def fetch_domain() -> Domain:
    """The fetch domain, parsed once per process."""
    return parse_domain(read_file(DOMAIN_FILE))


def fetch_problem(domain: Domain, item: str, objects: dict[str, list[str]], atoms: list[list[str]]) -> Problem:
    """The problem 'deliver `item`' over the given typed objects and initial atoms."""
    typed: dict[str, str] = {}
    for kind, names in objects.items():
        if kind not in domain.supertype:
            raise BadFacts(f"unknown object type {kind!r}")
        typed.update((n, kind) for n in names)
    for atom in atoms:
        if not atom or atom[0] not in domain.predicates:
            raise BadFacts(f"unknown predicate in atom {atom!r}")
        if len(atom) - 1 != domain.predicates[atom[0]]:
            raise BadFacts(f"atom {atom!r} has the wrong number of arguments")
        unknown = [a for a in atom[1:] if a not in typed]
        if unknown:
            raise BadFacts(f"atom {atom!r} names unknown objects {unknown}")
    if typed.get(item) != "item":
        raise UnknownObject(f"unknown object {item!r}: not an item of the facts")
    goal = Literal(("delivered", item), True)
    return Problem(f"fetch-{item}", domain, typed, frozenset(tuple(a) for a in atoms), goal)


def _is_candidate_of(atom: list[str], item: str) -> bool:
    """Whether the atom is ["candidate", item, workspace]."""
    return len(atom) == 3 and atom[0] == "candidate" and atom[1] == item


def candidates(item: str, atoms: list[list[str]]) -> list[str]:
    """The item's candidate workspaces in the KB's order (most likely first)."""
    return [a[2] for a in atoms if _is_candidate_of(a, item)]


def _searched_workspace(plan: Plan) -> str:
    """The workspace the plan searches or grasps from, '' if neither."""
    return next((args[1] for name, args in plan.steps if name in ("search", "grasp")), "")


def plan_fetch(
    item: str, objects: dict[str, list[str]], atoms: list[list[str]], search: SearchName, limits: Limits
) -> FetchPlan:
    """Plan delivering `item`, committing to the first candidate workspace that admits a plan."""
    domain = fetch_domain()
    full = fetch_problem(domain, item, objects, atoms)
    deadline = time.perf_counter() + limits.time_s
    others = [a for a in atoms if not _is_candidate_of(a, item)]
    for workspace in candidates(item, atoms):
        problem = fetch_problem(domain, item, objects, others + [["candidate", item, workspace]])
        remaining = Limits(max(deadline - time.perf_counter(), 0.0), limits.memory_mb)
        try:
            plan = solve(problem, search, remaining)
        except GoalUnreachable:
            continue
        return FetchPlan(plan, _searched_workspace(plan))
    try:
        plan = solve(full, search, Limits(max(deadline - time.perf_counter(), 0.0), limits.memory_mb))
    except GoalUnreachable as exc:
        if not any(a[0] in ("candidate", "located", "holding", "on-tray") and a[1:2] == [item] for a in atoms):
            raise GoalUnreachable(f"{exc}: no candidate workspace is left for {item}") from exc
        raise
    return FetchPlan(plan, _searched_workspace(plan))


def symbol(name: str, args: tuple[str, ...]) -> str:
    """The action in the thesis's notation, e.g. move(base, near, workspace_of(MilkBox0))."""
    if name == "move-to-workspace":
        return f"move(base, near, workspace_of({args[0]}))"
    if name == "move-to-object":
        return f"move(base, near, {args[0]})"
    if name == "move-to-user":
        return f"move(base, near, {args[1]})"
    return f"{name.replace('-', '_')}({args[0]})"


def mental_actions(name: str, args: tuple[str, ...]) -> list[str]:
    """The grounding requests a step needs before it can run (thesis Fig. 6.2)."""
    if name == "move-to-workspace":
        return [f"ground(near, base_poses(search(workspace_of({args[0]}))))"]
    if name == "move-to-object":
        return [f"ground(near, base_region(grasp({args[0]})))"]
    return []
