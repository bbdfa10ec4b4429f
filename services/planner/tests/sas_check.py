"""A second, independent plan check: Fast Downward's translator grounds the PDDL into its SAS+
task (its own parser, normalisation of ADL, reachability grounding and action costs, none of
ours), and the plan is replayed on that task, with conditional effects and axioms as FD's search
reads them (its `output.sas` format, version 3)."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from services.planner.fd import driver

Condition = tuple[int, int]
"""(variable, value)."""


@dataclass(frozen=True, slots=True)
class Operator:
    """A ground operator: prevail conditions, effects (conditions, variable, required value or -1, new value), cost."""

    name: str
    prevail: tuple[Condition, ...]
    effects: tuple[tuple[tuple[Condition, ...], int, int, int], ...]
    cost: int


@dataclass(frozen=True, slots=True)
class SasTask:
    """Fast Downward's ground task: initial values, goal, operators by name, axioms by layer."""

    init: tuple[int, ...]
    goal: tuple[Condition, ...]
    operators: dict[str, list[Operator]]
    axioms: list[list[tuple[tuple[Condition, ...], int, int]]]
    derived: tuple[int, ...]
    metric: bool


def translate(domain_file: Path, problem_file: Path, timeout_s: float = 300.0) -> SasTask:
    """Run Fast Downward's translator on the files and read the SAS+ task it writes."""
    script = driver()
    assert script is not None, "up-fast-downward is not installed"
    with tempfile.TemporaryDirectory() as work:
        done = subprocess.run([sys.executable, str(script), "--translate", str(domain_file.resolve()), str(problem_file.resolve())],
                              cwd=work, capture_output=True, text=True, timeout=timeout_s, check=False)
        sas = Path(work) / "output.sas"
        assert done.returncode == 0 and sas.is_file(), done.stdout[-2000:]
        return parse_sas(sas.read_text())


def parse_sas(text: str) -> SasTask:
    """Read an `output.sas` text."""
    words = iter(text.split("\n"))

    def line() -> str:
        return next(words).strip()

    def ints(n: int) -> Iterator[list[int]]:
        for _ in range(n):
            yield [int(x) for x in line().split()]

    assert line() == "begin_version" and line() == "3" and line() == "end_version"
    assert line() == "begin_metric"
    metric = line() == "1"
    assert line() == "end_metric"
    layers: list[int] = []
    for _ in range(int(line())):
        assert line() == "begin_variable"
        line()
        layers.append(int(line()))
        for _ in range(int(line())):
            line()
        assert line() == "end_variable"
    for _ in range(int(line())):
        assert line() == "begin_mutex_group"
        for _ in range(int(line())):
            line()
        assert line() == "end_mutex_group"
    assert line() == "begin_state"
    init = tuple(int(line()) for _ in layers)
    assert line() == "end_state" and line() == "begin_goal"
    goal = tuple((v, x) for v, x in ints(int(line())))
    assert line() == "end_goal"
    operators: dict[str, list[Operator]] = {}
    for _ in range(int(line())):
        assert line() == "begin_operator"
        name = line()
        prevail = tuple((v, x) for v, x in ints(int(line())))
        effects = []
        for row in ints(int(line())):
            n = row[0]
            conds = tuple((row[1 + 2 * k], row[2 + 2 * k]) for k in range(n))
            effects.append((conds, row[1 + 2 * n], row[2 + 2 * n], row[3 + 2 * n]))
        operators.setdefault(name, []).append(Operator(name, prevail, tuple(effects), int(line())))
        assert line() == "end_operator"
    axioms: list[list[tuple[tuple[Condition, ...], int, int]]] = [[] for _ in range(max(layers, default=-1) + 1)]
    for _ in range(int(line())):
        assert line() == "begin_rule"
        conds = tuple((v, x) for v, x in ints(int(line())))
        var, _, post = (int(x) for x in line().split())
        axioms[layers[var]].append((conds, var, post))
        assert line() == "end_rule"
    derived = tuple(v for v, layer in enumerate(layers) if layer >= 0)
    return SasTask(init, goal, operators, axioms, derived, metric)


def _holds(state: list[int], conditions: Sequence[Condition]) -> bool:
    return all(state[v] == x for v, x in conditions)


def _evaluate_axioms(task: SasTask, state: list[int]) -> None:
    """Derived variables from their default (initial) values, layer by layer to a fixpoint."""
    for v in task.derived:
        state[v] = task.init[v]
    for rules in task.axioms:
        changed = True
        while changed:
            changed = False
            for conds, var, post in rules:
                if state[var] != post and _holds(state, conds):
                    state[var] = post
                    changed = True


def _applicable(op: Operator, state: list[int]) -> bool:
    return _holds(state, op.prevail) and all(pre in (-1, state[v]) for conds, v, pre, _ in op.effects if not conds)


def replay(task: SasTask, plan: Sequence[tuple[str, Sequence[str]]]) -> int:
    """The plan's cost on FD's task (its length without a metric); AssertionError naming the first
    step no operator of that name can take, or a goal that does not hold at the end."""
    state = list(task.init)
    _evaluate_axioms(task, state)
    total = 0
    for step, (name, args) in enumerate(plan, start=1):
        label = " ".join((name, *args)).lower()
        candidates = [op for op in task.operators.get(label, []) if _applicable(op, state)]
        assert candidates, f"step {step} ({label}): no applicable operator of that name in Fast Downward's grounding"
        op = candidates[0]
        before = list(state)
        for conds, var, pre, post in op.effects:
            if _holds(before, conds):
                assert pre in (-1, before[var]), f"step {step} ({label}): effect precondition fails"
                state[var] = post
        _evaluate_axioms(task, state)
        total += op.cost if task.metric else 1
    assert _holds(state, task.goal), "the goal does not hold at the end on Fast Downward's grounding"
    return total
