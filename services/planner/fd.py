"""Fast Downward as the benchmark's anchor: the planner the `up-fast-downward` wheel ships, run as
a whole command (translator and search) on the same PDDL files, with configurations comparable
to ours: lazy greedy best-first with h_FF (preferred operators) and A* with h_max."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from services.planner.bench import Run, children_cpu
from shared.messages.planner import SearchName

CONFIGS: dict[SearchName, list[str]] = {
    "gbfs": ["--evaluator", "h=ff()", "--search", "lazy_greedy([h], preferred=[h])"],
    "astar": ["--search", "astar(hmax())"],
}
OPTIMAL = ["--search", "astar(lmcut())"]
"""A* with LM-cut: Fast Downward's usual optimal configuration, the reference for optimal costs."""
_COST = re.compile(r"; cost = (\d+)")


def driver() -> Path | None:
    """The Fast Downward driver script inside the installed wheel, or None when it is missing."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        return None
    script = Path(next(iter(spec.submodule_search_locations))) / "downward" / "fast-downward.py"
    return script if script.is_file() else None


def fd_run(domain_file: Path, problem_file: Path, search: SearchName, timeout_s: float, config: list[str] | None = None) -> Run:
    """One whole Fast Downward call: its CPU time (driver, translator, search), plan length and cost;
    `config` replaces the configuration comparable to `search`."""
    script = driver()
    if script is None:
        return Run(None, None, None, "up-fast-downward is not installed")
    with tempfile.TemporaryDirectory() as work:
        plan = Path(work) / "plan"
        argv = [sys.executable, str(script), "--plan-file", str(plan), str(domain_file.resolve()), str(problem_file.resolve()), *(config or CONFIGS[search])]
        before = children_cpu()
        try:
            done = subprocess.run(argv, cwd=work, capture_output=True, text=True, timeout=timeout_s, check=False)
        except subprocess.TimeoutExpired:
            return Run(None, None)
        seconds = children_cpu() - before
        if done.returncode != 0 or not plan.is_file():
            last = (done.stdout.strip().splitlines() or ["no output"])[-1]
            return Run(None, None, None, f"exit {done.returncode}: {last[:100]}")
        lines = plan.read_text().splitlines()
        steps = [ln for ln in lines if ln.startswith("(")]
        cost = next((int(m.group(1)) for ln in lines if (m := _COST.match(ln))), len(steps))
        return Run(seconds, len(steps), cost)


SEARCH_UNSUPPORTED = 34
"""Fast Downward's exit code when the heuristic does not support the task (LM-cut and
conditional effects)."""


def optimal_run(domain_file: Path, problem_file: Path, timeout_s: float) -> Run:
    """Fast Downward's optimal plan: A* + LM-cut, or A* + h_max where LM-cut refuses the task."""
    run = fd_run(domain_file, problem_file, "astar", timeout_s, OPTIMAL)
    if run.error.startswith(f"exit {SEARCH_UNSUPPORTED}:"):
        return fd_run(domain_file, problem_file, "astar", timeout_s)
    return run
