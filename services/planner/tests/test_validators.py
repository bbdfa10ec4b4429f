"""Independent validation on every shipped IPC domain.  Every shipped task's plans (both searches)
are replayed on Fast Downward's own grounding of the PDDL (`sas_check`: its translator, not our
parser or grounding) and their cost must match there.  Besides, our plans (both searches) on each domain's
first shipped task are checked by pyval (pddl-pyvalidator, which reads the PDDL with the
unified-planning library, not ours), and A*'s cost equals the optimal cost Fast Downward's A* +
LM-cut (h_max with conditional effects) finds, on the domains with action costs, equality and ADL
too. One task per domain keeps the suite within CI's budget: pyval needs minutes for a single
longer plan (nomystery 2 took over 4 minutes), while every shipped task's plan is still checked
against pyperplan's grounding in the peer suite and by our own validator. The few tasks our A* or
greedy search needs tens of seconds for are left out (listed in HARD). pyval cannot parse
`(either ...)` types (storage, zenotravel): there only Fast Downward's cost check runs."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from services.planner.fd import optimal_run
from services.planner.ipc import domains, task_numbers, task_paths
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import SEARCHES, solve
from services.planner.search import Limits
from services.planner.sexpr import read_file
from shared.messages.planner import SearchName

from .sas_check import SasTask, replay, translate

HARD: dict[str, dict[str, set[int]]] = {
    "astar": {
        "depot": {3, 4},
        "elevators": {3, 4},
        "satellite": {4},
        "freecell": {2, 3},
        "mprime": {2},
        "mystery": {2},
        "scanalyzer-08-strips": {1, 2},
        "transport-opt08-strips": {3},
        "woodworking-opt08-strips": {3},
    },
    "gbfs": {},
}
CASES = [(d, ns[0], s) for d in domains() for s in SEARCHES
         if (ns := [n for n in task_numbers(d) if n not in HARD[s].get(d, set())])]


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize(("domain", "number", "search"), CASES, ids=[f"{d}-{n:02d}-{s}" for d, n, s in CASES])
def test_pyval_accepts_the_plan_and_astar_cost_is_optimal_per_fast_downward(domain: str, number: int, search: SearchName, tmp_path: Path) -> None:
    from pyval import PDDLValidator

    ((domain_file, problem_file),) = task_paths(domain, [number])
    plan = solve(parse_problem(read_file(problem_file), parse_domain(read_file(domain_file))), search, Limits(120.0, 4096.0))
    plan_file = tmp_path / "plan"
    plan_file.write_text("".join(f"({' '.join((name, *args))})\n" for name, args in plan.steps))
    readable = "(either" not in domain_file.read_text(encoding="utf-8").lower()
    if not readable and search != "astar":
        pytest.skip("pyval cannot parse (either ...) types; this plan is checked against pyperplan in the peer suite")
    if readable:
        result = PDDLValidator().validate(domain_path=str(domain_file), problem_path=str(problem_file), plan_path=str(plan_file))
        assert result.is_valid, result.report() if callable(getattr(result, "report", None)) else result.status
    if search == "astar":
        reference = optimal_run(domain_file, problem_file, 300.0)
        assert reference.cost is not None, reference.error or "Fast Downward was cut off"
        assert plan.cost == reference.cost


EVERY = [(d, n, s) for d in domains() for s in SEARCHES for n in task_numbers(d) if n not in HARD[s].get(d, set())]


@functools.cache
def _fd_task(domain: str, number: int) -> SasTask:
    """Fast Downward's grounding of one shipped task, translated once for both searches."""
    ((domain_file, problem_file),) = task_paths(domain, [number])
    return translate(domain_file, problem_file)


@pytest.mark.slow
@pytest.mark.timeout(600)
@pytest.mark.parametrize(("domain", "number", "search"), EVERY, ids=[f"{d}-{n:02d}-{s}" for d, n, s in EVERY])
def test_every_shipped_plan_replays_on_fast_downwards_grounding_at_its_cost(domain: str, number: int, search: SearchName) -> None:
    ((domain_file, problem_file),) = task_paths(domain, [number])
    plan = solve(parse_problem(read_file(problem_file), parse_domain(read_file(domain_file))), search, Limits(120.0, 4096.0))
    assert replay(_fd_task(domain, number), plan.steps) == plan.cost


def test_the_replay_on_fast_downwards_grounding_rejects_a_broken_plan() -> None:
    ((domain_file, problem_file),) = task_paths("miconic-simpleadl", [1])
    plan = solve(parse_problem(read_file(problem_file), parse_domain(read_file(domain_file))), "astar")
    task = _fd_task("miconic-simpleadl", 1)
    assert replay(task, plan.steps) == plan.cost
    with pytest.raises(AssertionError, match="goal does not hold"):
        replay(task, plan.steps[:-1])
    with pytest.raises(AssertionError, match="step 1"):
        replay(task, plan.steps[1:])
