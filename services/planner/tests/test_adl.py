"""The PDDL beyond STRIPS that is compiled away (equality, disjunctive, quantified and implied
preconditions and goals, conditional and universal effects) and action costs: every plan is
validated against the lifted problem, and A*'s cost equals that of a reference uniform-cost
search that applies the lifted semantics directly (no normalisation, no grounding of ours)."""

from __future__ import annotations

import heapq
import itertools

import pytest

from services.planner.model import Problem
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import SEARCHES, solve
from services.planner.sexpr import PddlError
from services.planner.validate import effects, holds
from shared.messages.planner import SearchName

BRIEFCASE = """(define (domain briefcase)
  (:requirements :adl :equality)
  (:types place thing)
  (:predicates (at-b ?l - place) (at ?t - thing ?l - place) (in ?t - thing))
  (:action move :parameters (?from ?to - place)
    :precondition (and (at-b ?from) (not (= ?from ?to)))
    :effect (and (at-b ?to) (not (at-b ?from))
                 (forall (?t - thing) (when (in ?t) (and (at ?t ?to) (not (at ?t ?from)))))))
  (:action put-in :parameters (?t - thing ?l - place)
    :precondition (and (at ?t ?l) (at-b ?l) (not (in ?t)))
    :effect (in ?t))
  (:action take-out :parameters (?t - thing)
    :precondition (in ?t)
    :effect (not (in ?t))))
"""
BRIEFCASE_PROBLEM = """(define (problem bc) (:domain briefcase)
  (:objects home office shop - place dict paper - thing)
  (:init (at-b home) (at dict home) (at paper shop))
  (:goal (and (at dict office) (at paper office) (forall (?t - thing) (not (in ?t))))))
"""

ROADS = """(define (domain roads)
  (:requirements :typing :action-costs :disjunctive-preconditions :existential-preconditions)
  (:types city)
  (:predicates (at ?c - city) (road ?a ?b - city) (ferry ?a ?b - city) (visited ?c - city))
  (:functions (total-cost) - number (length ?a ?b - city) - number)
  (:action drive :parameters (?a ?b - city)
    :precondition (and (at ?a) (or (road ?a ?b) (road ?b ?a)))
    :effect (and (at ?b) (not (at ?a)) (visited ?b) (increase (total-cost) (length ?a ?b))))
  (:action sail :parameters (?a ?b - city)
    :precondition (and (at ?a) (ferry ?a ?b) (exists (?c - city) (visited ?c)))
    :effect (and (at ?b) (not (at ?a)) (visited ?b) (increase (total-cost) 7))))
"""
ROADS_PROBLEM = """(define (problem trip) (:domain roads)
  (:objects a b c d e - city)
  (:init (at a) (road a b) (road b c) (road c d) (road e d) (road a e) (ferry b d)
    (= (length a b) 2) (= (length b a) 2) (= (length b c) 2) (= (length c b) 2) (= (length c d) 2)
    (= (length d c) 2) (= (length e d) 9) (= (length d e) 9) (= (length a e) 1) (= (length e a) 1)
    (= (total-cost) 0))
  (:goal (or (and (at d) (visited c)) (and (at e) (imply (visited d) (visited b)) (exists (?x - city) (and (visited ?x) (not (= ?x e)))))))
  (:metric minimize (total-cost)))
"""


def _reference_cost(problem: Problem) -> int:
    """Uniform-cost search over the lifted semantics: every binding of every action, the precondition
    and effects evaluated as formulas; the cheapest plan's cost."""
    domain = problem.domain
    start = frozenset(problem.init)
    frontier = [(0, 0, start)]
    best = {start: 0}
    tie = itertools.count()
    while frontier:
        cost, _, state = heapq.heappop(frontier)
        if cost > best[state]:
            continue
        if holds(problem, problem.goal, state, {}):
            return cost
        for action in domain.actions:
            for args in itertools.product(*(problem.objects_of(p.types) for p in action.parameters)):
                binding = {p.name: a for p, a in zip(action.parameters, args, strict=True)}
                if not holds(problem, action.precondition, state, binding):
                    continue
                add, delete = effects(problem, action, state, binding)
                nxt = (state - delete) | add
                c = cost + problem.cost_of(action.cost, binding)
                if c < best.get(nxt, c + 1):
                    best[nxt] = c
                    heapq.heappush(frontier, (c, next(tie), nxt))
    raise AssertionError("reference search found no plan")


CASES = [("briefcase", BRIEFCASE, BRIEFCASE_PROBLEM), ("roads", ROADS, ROADS_PROBLEM)]


@pytest.mark.parametrize(("name", "domain", "problem"), CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("search", list(SEARCHES))
def test_compiled_pddl_plans_validate_and_astar_is_cheapest(name: str, domain: str, problem: str, search: SearchName) -> None:
    task = parse_problem(problem, parse_domain(domain))
    plan = solve(task, search)
    assert plan.steps and plan.cost >= _reference_cost(task)
    if search == "astar":
        assert plan.cost == _reference_cost(task)


def test_briefcase_carries_what_is_inside() -> None:
    plan = solve(parse_problem(BRIEFCASE_PROBLEM, parse_domain(BRIEFCASE)), "astar")
    assert plan.steps == [
        ("put-in", ("dict", "home")),
        ("move", ("home", "shop")),
        ("put-in", ("paper", "shop")),
        ("move", ("shop", "office")),
        ("take-out", ("dict",)),
        ("take-out", ("paper",)),
    ]
    assert plan.cost == 6


def test_action_costs_pick_the_cheap_route_and_report_its_cost() -> None:
    task = parse_problem(ROADS_PROBLEM, parse_domain(ROADS))
    plan = solve(task, "astar")
    assert plan.steps == [("drive", ("a", "e")), ("drive", ("e", "a")), ("drive", ("a", "e"))] and plan.cost == 3
    dear = parse_problem(ROADS_PROBLEM.replace("(= (length e a) 1)", "(= (length e a) 9)"), parse_domain(ROADS))
    assert solve(dear, "astar").steps == [("drive", ("a", "b")), ("drive", ("b", "a")), ("drive", ("a", "e"))]  # cost 5, not 1 + 9 + 1
    unit = parse_problem(ROADS_PROBLEM.replace("(:metric minimize (total-cost))", ""), parse_domain(ROADS))
    plan = solve(unit, "astar")
    assert plan.cost == len(plan.steps) == _reference_cost(unit) == 3  # without the metric every action costs 1


def test_an_undefined_cost_is_a_clear_error() -> None:
    task = parse_problem(ROADS_PROBLEM.replace("(= (length a b) 2) ", "").replace("(= (length a e) 1) ", ""), parse_domain(ROADS))
    with pytest.raises(PddlError, match=r"no value for \(length a [be]\) in ':init'"):
        solve(task, "astar")


def test_goal_with_only_false_disjuncts_is_unreachable() -> None:
    from services.planner.search import GoalUnreachable

    task = parse_problem(BRIEFCASE_PROBLEM.replace("(forall (?t - thing) (not (in ?t)))", "(exists (?p - place) (and (at-b ?p) (not (= ?p ?p))))"), parse_domain(BRIEFCASE))
    with pytest.raises(GoalUnreachable):
        solve(task, "astar")
