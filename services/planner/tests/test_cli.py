"""`srs plan` on PDDL files: prints the validated plan, or a clear error naming the file and line."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from services.planner.cli import plan_cmd
from services.planner.fetch import DOMAIN_FILE

PROBLEM = """(define (problem get-milk) (:domain fetch)
  (:objects MilkBox0 - item Dishwasher0 Table0 - workspace home order - place)
  (:init (robot-at home) (gripper-empty) (user-at order) (candidate MilkBox0 Table0))
  (:goal (delivered MilkBox0)))
"""


def test_plan_prints_the_fetch_plan(tmp_path: Path) -> None:
    problem = tmp_path / "get-milk.pddl"
    problem.write_text(PROBLEM)
    result = CliRunner().invoke(plan_cmd, ["--domain", str(DOMAIN_FILE), "--problem", str(problem)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0] == "(move-to-workspace milkbox0 table0 home)"
    assert lines[6] == "(deliver milkbox0 order)"
    assert lines[7].startswith("; 7 steps, cost 7, astar")


def test_plan_reports_errors_with_file_and_line(tmp_path: Path) -> None:
    problem = tmp_path / "bad.pddl"
    problem.write_text(PROBLEM.replace("(delivered MilkBox0)", "(> (battery) 0)"))
    result = CliRunner().invoke(plan_cmd, ["--domain", str(DOMAIN_FILE), "--problem", str(problem)])
    assert result.exit_code == 1
    assert f"{problem}: line 4: numeric fluents ('>') is outside the planner's PDDL" in result.output
    problem.write_text(PROBLEM.replace("(candidate MilkBox0 Table0)", ""))
    result = CliRunner().invoke(plan_cmd, ["--domain", str(DOMAIN_FILE), "--problem", str(problem)])
    assert result.exit_code == 1 and "no solution: goal unreachable" in result.output


def test_the_command_offers_exactly_the_registered_searches() -> None:
    from typing import get_args

    from services.planner.cli import SEARCH_CHOICE
    from services.planner.planner import SEARCHES
    from shared.messages.planner import SearchName

    assert list(SEARCH_CHOICE.choices) == list(SEARCHES) == list(get_args(SearchName))
