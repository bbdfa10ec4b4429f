"""The searches against an exhaustive breadth-first reference on random small STRIPS tasks with
negative preconditions, plus the no-solution reasons and the per-request limits."""

from __future__ import annotations

from collections import deque

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.planner.instantiate import instantiate
from services.planner.model import Problem
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import SEARCHES, solve
from services.planner.search import GoalUnreachable, LimitReached, Limits
from services.planner.validate import InvalidPlan, validate

N_PROPS = 6


def _literals(draw: st.DrawFn, positive_only: bool) -> list[str]:
    """A random conjunction of propositions, some negated unless `positive_only`."""
    props = draw(st.lists(st.integers(0, N_PROPS - 1), max_size=3, unique=True))
    return [f"(p{i})" if positive_only or draw(st.booleans()) else f"(not (p{i}))" for i in props]


@st.composite
def random_task(draw: st.DrawFn) -> tuple[str, str]:
    """PDDL text of a random propositional task with negative preconditions and goals."""
    actions = []
    for k in range(draw(st.integers(1, 7))):
        pre = _literals(draw, positive_only=False)
        eff = _literals(draw, positive_only=False) or ["(p0)"]
        actions.append(f"(:action a{k} :parameters () :precondition (and {' '.join(pre)}) :effect (and {' '.join(eff)}))")
    preds = " ".join(f"(p{i})" for i in range(N_PROPS))
    domain = f"(define (domain rnd) (:requirements :strips :negative-preconditions) (:predicates {preds}) {' '.join(actions)})"
    init = draw(st.lists(st.integers(0, N_PROPS - 1), unique=True))
    goal = _literals(draw, positive_only=False)
    problem = f"(define (problem r) (:domain rnd) (:init {' '.join(f'(p{i})' for i in init)}) (:goal (and {' '.join(goal)})))"
    return domain, problem


def _bfs_length(problem: Problem) -> int | None:
    """Shortest plan length by exhaustive breadth-first search on atom sets, None if unsolvable."""
    task = instantiate(problem)
    start = task.init
    seen = {start}
    queue = deque([(start, 0)])
    while queue:
        state, depth = queue.popleft()
        if task.goal_pos <= state and not (task.goal_neg & state):
            return depth
        for a in task.actions:
            if a.pre_pos <= state and not (a.pre_neg & state):
                nxt = (state - a.delete) | a.add
                if nxt not in seen:
                    seen.add(nxt)
                    queue.append((nxt, depth + 1))
    return None


@settings(max_examples=150, deadline=None)
@given(random_task())
def test_astar_is_optimal_and_gbfs_valid_against_breadth_first_reference(texts: tuple[str, str]) -> None:
    problem = parse_problem(texts[1], parse_domain(texts[0]))
    shortest = _bfs_length(problem)
    for search in SEARCHES:
        if shortest is None:
            with pytest.raises(GoalUnreachable, match="goal unreachable"):
                solve(problem, search)
            continue
        plan = solve(problem, search)
        validate(problem, plan.steps)
        if search == "astar":
            assert len(plan.steps) == shortest
        else:
            assert len(plan.steps) >= shortest


CHAIN = "(define (domain chain) (:types n) (:predicates (at ?x - n) (next ?x ?y - n)) (:action go :parameters (?x ?y - n) :precondition (and (at ?x) (next ?x ?y)) :effect (and (at ?y) (not (at ?x)))))"


def _chain(n: int, wired: bool = True) -> Problem:
    """Walk along a line of n nodes from n0 to the last one; `wired=False` cuts the last link."""
    objects = " ".join(f"n{i}" for i in range(n))
    links = " ".join(f"(next n{i} n{i + 1})" for i in range(n - 1 if wired else n - 2))
    text = f"(define (problem c) (:domain chain) (:objects {objects} - n) (:init (at n0) {links}) (:goal (at n{n - 1})))"
    return parse_problem(text, parse_domain(CHAIN))


def test_unreachable_goal_gives_the_reason() -> None:
    with pytest.raises(GoalUnreachable, match="not even reachable when delete effects are ignored"):
        solve(_chain(5, wired=False))


def test_goal_reachable_only_when_deletes_are_ignored_exhausts_the_search() -> None:
    text = (
        "(define (domain lock) (:predicates (a) (b) (key))"
        " (:action use :parameters () :precondition (key) :effect (and (a) (not (key))))"
        " (:action other :parameters () :precondition (key) :effect (and (b) (not (key)))))"
    )
    problem = parse_problem("(define (problem l) (:domain lock) (:init (key)) (:goal (and (a) (b))))", parse_domain(text))
    for search in SEARCHES:
        with pytest.raises(GoalUnreachable, match="search space exhausted"):
            solve(problem, search)


def test_time_limit_stops_the_search() -> None:
    problem = parse_problem(
        "(define (problem g) (:domain gripper-strips) (:objects rooma roomb left right"
        + "".join(f" ball{i}" for i in range(12))
        + ") (:init (room rooma) (room roomb) (gripper left) (gripper right) (at-robby rooma) (free left) (free right)"
        + "".join(f" (ball ball{i}) (at ball{i} rooma)" for i in range(12))
        + ") (:goal (and" + "".join(f" (at ball{i} roomb)" for i in range(12)) + ")))",
        parse_domain(GRIPPER),
    )
    with pytest.raises(LimitReached, match="time limit of 0.05 s hit"):
        solve(problem, "astar", Limits(time_s=0.05))


def test_memory_limit_stops_the_search() -> None:
    with pytest.raises(LimitReached, match="memory limit of 0.001 MB hit"):
        solve(_chain(400), "astar", Limits(memory_mb=0.001))


def test_validator_rejects_a_broken_plan() -> None:
    problem = _chain(4)
    steps = solve(problem).steps
    assert [s[1] for s in steps] == [("n0", "n1"), ("n1", "n2"), ("n2", "n3")]
    with pytest.raises(InvalidPlan, match=r"step 2 \(go n2 n3\): precondition"):
        validate(problem, [steps[0], steps[2]])
    with pytest.raises(InvalidPlan, match="does not hold at the end"):
        validate(problem, steps[:2])
    with pytest.raises(InvalidPlan, match="is not of type n"):
        validate(problem, [("go", ("n0", "ghost"))])


GRIPPER = """(define (domain gripper-strips)
   (:predicates (room ?r) (ball ?b) (gripper ?g) (at-robby ?r) (at ?b ?r) (free ?g) (carry ?o ?g))
   (:action move :parameters (?from ?to) :precondition (and (room ?from) (room ?to) (at-robby ?from))
       :effect (and (at-robby ?to) (not (at-robby ?from))))
   (:action pick :parameters (?obj ?room ?gripper)
       :precondition (and (ball ?obj) (room ?room) (gripper ?gripper) (at ?obj ?room) (at-robby ?room) (free ?gripper))
       :effect (and (carry ?obj ?gripper) (not (at ?obj ?room)) (not (free ?gripper))))
   (:action drop :parameters (?obj ?room ?gripper)
       :precondition (and (ball ?obj) (room ?room) (gripper ?gripper) (carry ?obj ?gripper) (at-robby ?room))
       :effect (and (at ?obj ?room) (free ?gripper) (not (carry ?obj ?gripper)))))
"""
