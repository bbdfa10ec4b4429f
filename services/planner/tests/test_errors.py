"""Malformed input gets one line naming the file and where it breaks, never a traceback: bytes that
are not UTF-8, binary files, deep nesting, a missing ')'; a byte-order mark is accepted."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from services.planner.cli import plan_cmd
from services.planner.ipc import domain_file
from services.planner.model import Junction, Literal
from services.planner.parser import parse_domain, parse_problem
from services.planner.sexpr import MAX_DEPTH, PddlError, read_file

DOMAIN = """(define (domain toy)
  (:predicates (p) (q))
  (:action a :parameters () :precondition (p) :effect (q))
  (:action b :parameters () :precondition (q) :effect (p)))
"""
PROBLEM = "(define (problem t) (:domain toy) (:init (p)) (:goal (and (q) (p))))\n"


def _plan(tmp_path: Path, domain: bytes, problem: bytes) -> tuple[int, str]:
    """Run `srs plan` on the two texts; exit code and output."""
    (tmp_path / "d.pddl").write_bytes(domain)
    (tmp_path / "p.pddl").write_bytes(problem)
    result = CliRunner().invoke(plan_cmd, ["--domain", str(tmp_path / "d.pddl"), "--problem", str(tmp_path / "p.pddl")])
    return result.exit_code, result.output


def test_latin1_byte_in_a_comment_names_file_offset_and_line(tmp_path: Path) -> None:
    text = DOMAIN.replace("(:predicates", "; caf\xe9\n  (:predicates").encode("latin-1")
    code, out = _plan(tmp_path, text, PROBLEM.encode())
    offset = text.index(b"\xe9")
    assert code == 1
    assert out.strip() == f"Error: {tmp_path / 'd.pddl'}: line 2: not UTF-8 text: byte 0xe9 at byte offset {offset}"


def test_binary_file_is_refused_in_one_line_by_the_real_command(tmp_path: Path) -> None:
    (tmp_path / "d.pddl").write_text(DOMAIN)
    (tmp_path / "p.pddl").write_bytes(bytes(range(256)) * 4)
    done = subprocess.run(
        [sys.executable, "-m", "shared.cli", "plan", "--domain", str(tmp_path / "d.pddl"), "--problem", str(tmp_path / "p.pddl")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [f"Error: {tmp_path / 'p.pddl'}: line 1: binary data, not PDDL text: NUL byte at byte offset 0"]


def test_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    code, out = _plan(tmp_path, b"\xef\xbb\xbf" + DOMAIN.encode(), b"\xef\xbb\xbf" + PROBLEM.encode())
    assert code == 0, out
    assert out.splitlines()[0] == "(a)"
    assert parse_domain("\ufeff" + DOMAIN).name == "toy"


def test_deep_nesting_is_a_clear_error_not_a_crash() -> None:
    domain = parse_domain(DOMAIN)
    deep = "(and " * 500 + "(q)" + ")" * 500
    with pytest.raises(PddlError, match=rf"line 1: parentheses nested deeper than {MAX_DEPTH} levels"):
        parse_problem(f"(define (problem t) (:domain toy) (:init (p)) (:goal {deep}))", domain)
    just_inside = "(and " * (MAX_DEPTH - 4) + "(q)" + ")" * (MAX_DEPTH - 4)
    problem = parse_problem(f"(define (problem t) (:domain toy) (:init (p)) (:goal {just_inside}))", domain)
    goal = problem.goal
    for _ in range(MAX_DEPTH - 5):
        assert isinstance(goal, Junction)
        (goal,) = goal.parts
    assert goal == Junction("and", (Literal(("q",), True),))


def test_missing_paren_is_reported_where_the_unclosed_list_opens() -> None:
    broken = DOMAIN.replace(":effect (q))", ":effect (q)")
    with pytest.raises(PddlError, match=r"^line 3: unbalanced '\(': a '\)' is missing in the list opened here \(:action a ...\)$"):
        parse_domain(broken)
    broken = DOMAIN.replace("(q))\n  (:action a", "(q)\n  (:action a")
    with pytest.raises(PddlError, match=r"^line 2: .* \(:predicates ...\)$"):
        parse_domain(broken)
    with pytest.raises(PddlError, match=r"^line 1: .* \(:goal ...\)$"):
        parse_problem(PROBLEM.replace("(p))))", "(p)))"), parse_domain(DOMAIN))


def test_read_file_reports_the_line_of_a_bad_byte(tmp_path: Path) -> None:
    path = tmp_path / "x.pddl"
    path.write_bytes(b"(define\n(domain d)\n\xff)")
    with pytest.raises(PddlError, match=r"^line 3: not UTF-8 text: byte 0xff at byte offset 19$"):
        read_file(path)


def test_a_task_with_its_own_domain_file_uses_it(tmp_path: Path) -> None:
    (tmp_path / "domain.pddl").write_text(DOMAIN)
    (tmp_path / "domain02.pddl").write_text(DOMAIN)
    assert domain_file(tmp_path, 1) == tmp_path / "domain.pddl"
    assert domain_file(tmp_path, 2) == tmp_path / "domain02.pddl"
