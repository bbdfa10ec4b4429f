"""Peer suite: on IPC tasks that pyperplan reads (STRIPS; not equality, action costs or ADL) and
solves quickly with the same search, our plan is valid (checked by pyperplan's own grounding, a
second reading of the PDDL) and, with A*, as short as pyperplan's optimal one.  Elevators is
absent from the A* list: pyperplan's A* + h_max needs minutes even on its first task.  The other
shipped domains are checked by `test_validators.py` (pyval and Fast Downward)."""

from __future__ import annotations

import logging

import pytest
from pyperplan.planner import HEURISTICS, SEARCHES, _ground, _parse

from services.planner.ipc import task_paths
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import solve
from services.planner.search import Limits
from services.planner.sexpr import read_file
from shared.messages.planner import SearchName

ASTAR_TASKS = {
    "blocks": [1, 2, 3, 4],
    "depot": [1],
    "gripper": [1, 2, 3],
    "logistics": [1, 2, 3],
    "miconic": [1, 2, 3, 4],
    "movie": [1, 2],
    "rovers": [1, 2, 3, 4],
    "satellite": [1, 2],
    "zenotravel": [1, 2, 4],
    "airport": [1, 2, 3],
    "driverlog": [1],
    "mystery": [1, 3],
    "psr-small": [1, 2, 3],
    "storage": [1, 2, 3],
    "tpp": [1, 2, 3],
    "visitall-opt11-strips": [1, 2, 3],
}
GBFS_TASKS = (
    {d: [1, 2, 3, 4] for d in ("blocks", "elevators", "gripper", "logistics", "miconic", "movie", "rovers", "satellite", "zenotravel")}
    | {"depot": [1, 2, 3], "freecell": [1], "mystery": [1, 3]}
    | {d: [1, 2, 3] for d in ("airport", "driverlog", "psr-small", "storage", "tpp", "visitall-opt11-strips")}
)
PYPERPLAN = {"astar": ("astar", "hmax"), "gbfs": ("gbf", "hff")}

CASES = [(d, n, "astar") for d, ns in ASTAR_TASKS.items() for n in ns] + [(d, n, "gbfs") for d, ns in GBFS_TASKS.items() for n in ns]


@pytest.mark.parametrize(("domain", "number", "search"), CASES, ids=[f"{d}-{n:02d}-{s}" for d, n, s in CASES])
def test_plan_is_valid_and_astar_length_matches_pyperplan(domain: str, number: int, search: SearchName) -> None:
    ((domain_file, problem_file),) = task_paths(domain, [number])
    logging.disable(logging.CRITICAL)
    their_task = _ground(_parse(str(domain_file), str(problem_file)))
    name, heuristic = PYPERPLAN[search]
    theirs = SEARCHES[name](their_task, HEURISTICS[heuristic](their_task))
    assert theirs is not None

    # the service's 10 s wall-clock default is for callers; this suite checks plans, on machines as loaded as they come
    ours = solve(parse_problem(read_file(problem_file), parse_domain(read_file(domain_file))), search, Limits(120.0, 4096.0))

    operators = {op.name: op for op in their_task.operators}
    state = their_task.initial_state
    for step_name, args in ours.steps:
        op = operators[f"({' '.join((step_name, *args))})"]
        assert op.applicable(state), f"{op.name} not applicable"
        state = op.apply(state)
    assert their_task.goal_reached(state)
    if search == "astar":
        assert len(ours.steps) == len(theirs)
