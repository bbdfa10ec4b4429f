"""The fetch task: build the problem from the KB's facts, plan it trying the candidate workspaces
in the KB's likelihood order, and present the plan in the thesis's notation with its mental
(grounding) actions (Fig. 6.2)."""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from services.planner.model import Atom, Domain, Literal, Problem
from services.planner.parser import parse_domain
from services.planner.planner import Plan, solve
from services.planner.search import GoalUnreachable, Limits
from services.planner.sexpr import read_file
from shared.errors import DomainError
from shared.messages.error_codes import ErrorCode
from shared.messages.planner import SearchName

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


Positions = Mapping[str, tuple[float, float]]
"""Where each location is on the floor plan, (x, y) in metres, as the KB's geometry says."""


def distances(locations: list[str], positions: Positions) -> dict[Atom, int] | None:
    """(distance a b) in whole centimetres between every two locations, straight line; None when
    a location has no position (the problem then has no metric: every action costs 1)."""
    if not all(loc in positions for loc in locations):
        return None
    return {("distance", a, b): round(100 * math.dist(positions[a], positions[b])) for a in locations for b in locations}


def fetch_problem(domain: Domain, item: str, objects: dict[str, list[str]], atoms: list[list[str]], positions: Positions | None = None) -> Problem:
    """The problem 'deliver `item`' over the given typed objects and initial atoms; with the
    locations' positions, moving costs its distance and the metric minimises the total."""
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
    locations = [n for n, kind in typed.items() if domain.is_subtype(kind, "location")]
    values = distances(locations, positions) if positions else None
    return Problem(f"fetch-{item}", domain, typed, frozenset(tuple(a) for a in atoms), goal, values or {}, values is not None)


def _is_candidate_of(atom: list[str], item: str) -> bool:
    """Whether the atom is ["candidate", item, workspace]."""
    return len(atom) == 3 and atom[0] == "candidate" and atom[1] == item


def candidates(item: str, atoms: list[list[str]]) -> list[str]:
    """The item's candidate workspaces in the KB's order (most likely first)."""
    return [a[2] for a in atoms if _is_candidate_of(a, item)]


def _searched_workspace(plan: Plan) -> str:
    """The workspace the plan searches or grasps from, '' if neither."""
    return next((args[1] for name, args in plan.steps if name in ("search", "grasp")), "")


ROUNDING_CM = 2
"""Slack for the travel bound: each move's cost is its distance rounded to a centimetre, so a plan
of a few moves may cost a little less than the straight-line distance it covers."""


def _travel_bound(atoms: list[list[str]], positions: Positions) -> Callable[[str], float] | None:
    """A lower bound on the travel (cm) of any plan searching workspace w: from the robot to w, then
    from w to the user, in straight lines (the triangle inequality); None when either is unknown."""
    at = next((a[1] for a in atoms if a[0] == "robot-at" and len(a) == 2), None)
    user = next((a[1] for a in atoms if a[0] == "user-at" and len(a) == 2), None)
    if at not in positions or user not in positions:
        return None
    here, there = positions[at], positions[user]  # type: ignore[index]
    return lambda w: 100 * (math.dist(here, positions[w]) + math.dist(positions[w], there)) - ROUNDING_CM


def plan_fetch(
    item: str, objects: dict[str, list[str]], atoms: list[list[str]], search: SearchName, limits: Limits, positions: Positions | None = None
) -> FetchPlan:
    """Plan delivering `item` through one candidate workspace: the KB's believed one when it admits
    a plan; else, with positions, the one whose plan travels least, i.e. the nearest (ties go to the
    KB's more likely one); else the first in the KB's order that admits a plan.  With positions the
    candidates are planned nearest first by a lower bound on their travel and the rest skipped once
    the best plan is no dearer than the next bound (one or two small searches, not one each).  A
    candidate the KB drops after a miss is not planned again, so replanning takes the next."""
    domain = fetch_domain()
    full = fetch_problem(domain, item, objects, atoms, positions)
    deadline = time.perf_counter() + limits.time_s
    others = [a for a in atoms if not _is_candidate_of(a, item)]
    listed = candidates(item, atoms)
    believed = [w for w in listed if ["believed", item, w] in atoms]
    rest = [w for w in listed if w not in believed]
    bound = _travel_bound(atoms, positions) if full.metric and positions else None
    best: FetchPlan | None = None
    for workspace in believed + (sorted(rest, key=bound) if bound else rest):
        if best is not None and bound and best.plan.cost <= bound(workspace):
            break
        problem = fetch_problem(domain, item, objects, others + [["candidate", item, workspace]], positions)
        remaining = Limits(max(deadline - time.perf_counter(), 0.0), limits.memory_mb)
        try:
            plan = solve(problem, search, remaining)
        except GoalUnreachable:
            continue
        if not problem.metric or workspace in believed:
            return FetchPlan(plan, _searched_workspace(plan))
        if best is None or plan.cost < best.plan.cost:
            best = FetchPlan(plan, _searched_workspace(plan))
    if best is not None:
        return best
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
