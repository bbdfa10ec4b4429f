"""`srs bench planner`: ours and pyperplan side by side on the same IPC tasks and searches (A* +
h_max, greedy best-first + h_FF), each timed from PDDL files to a plan inside a forked child so a
slow run can be cut off; plus the fetch task's planning latency.  Both planners are imported
before forking, so no run pays for imports."""

from __future__ import annotations

import logging
import multiprocessing as mp
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pyperplan.planner import HEURISTICS, SEARCHES, search_plan

from services.planner.fetch import fetch_domain, plan_fetch
from services.planner.ipc import task_paths
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import SearchName, solve
from services.planner.search import Limits
from services.planner.sexpr import read_file

PYPERPLAN_SEARCH = {"astar": ("astar", "hmax"), "gbfs": ("gbf", "hff")}


@dataclass(frozen=True, slots=True)
class Run:
    """Median seconds over the repeats and the plan length; None fields when the run was cut off."""

    seconds: float | None
    length: int | None


def ours(domain_file: Path, problem_file: Path, search: SearchName) -> int:
    """Parse, ground and solve with our planner; the plan length."""
    domain = parse_domain(read_file(domain_file))
    problem = parse_problem(read_file(problem_file), domain)
    return len(solve(problem, search, Limits(time_s=3600.0, memory_mb=1e6)).steps)


def pyperplan(domain_file: Path, problem_file: Path, search: SearchName) -> int:
    """Parse, ground and solve with pyperplan's own search and heuristic; the plan length."""
    logging.disable(logging.CRITICAL)
    name, heuristic = PYPERPLAN_SEARCH[search]
    solution = search_plan(str(domain_file), str(problem_file), SEARCHES[name], HEURISTICS[heuristic])
    if solution is None:
        raise RuntimeError(f"pyperplan found no plan for {problem_file}")
    return len(solution)


Solver = Callable[[Path, Path, SearchName], int]


def _child(solver: Solver, args: tuple[Path, Path, SearchName], repeat: int, conn: mp.connection.Connection) -> None:
    """Run the solver up to `repeat` times (stopping once the runs add up to a second), sending
    (CPU seconds, plan length) after each run and None at the end; CPU time, not wall time, so
    other load on the machine does not skew the ratios."""
    spent = 0.0
    for _ in range(repeat):
        t0 = time.process_time()
        length = solver(*args)
        seconds = time.process_time() - t0
        conn.send((seconds, length))
        spent += seconds
        if spent > 1.0:
            break
    conn.send(None)


def timed(solver: Solver, domain_file: Path, problem_file: Path, search: SearchName, repeat: int, timeout_s: float) -> Run:
    """Run a solver in a forked child; a run that takes over `timeout_s` cuts the task off."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(solver, (domain_file, problem_file, search), repeat, child))
    proc.start()
    child.close()
    runs: list[tuple[float, int]] = []
    cut_off = False
    while True:
        if not parent.poll(timeout_s):
            cut_off = True
            break
        message = parent.recv()
        if message is None:
            break
        runs.append(message)
    if proc.is_alive():
        proc.kill()
    proc.join()
    if cut_off or not runs:
        return Run(None, None)
    return Run(statistics.median(r[0] for r in runs), runs[-1][1])


def fetch_latencies(n: int) -> list[float]:
    """Seconds to plan 'get milk' from the KB's usual start state, n times in this process (the
    domain is parsed once beforehand, as the service does when it starts)."""
    fetch_domain()
    objects = {"item": ["MilkBox0"], "workspace": ["Dishwasher0", "Table0", "Fridge0", "Sink0"], "place": ["home", "order", "charging"]}
    atoms = [["robot-at", "home"], ["gripper-empty"], ["user-at", "order"]] + [["candidate", "MilkBox0", w] for w in objects["workspace"]]
    samples = []
    for _ in range(n):
        t0 = time.perf_counter()
        plan_fetch("MilkBox0", objects, atoms, "astar", Limits())
        samples.append(time.perf_counter() - t0)
    return samples


def startup_overheads(runs: int) -> dict[str, float]:
    """Median wall milliseconds that `srs plan --help` and a small `srs plan` (gripper task 1)
    take beyond the bare interpreter, all three started as fresh processes in this run."""
    srs = [sys.executable, "-m", "shared.cli"]
    ((dom, prob),) = task_paths("gripper", [1])
    commands = {"bare": [sys.executable, "-c", "pass"], "plan_help": [*srs, "plan", "--help"], "plan_small": [*srs, "plan", "--domain", str(dom), "--problem", str(prob)]}
    samples: dict[str, list[float]] = {k: [] for k in commands}
    for _ in range(runs):
        for key, argv in commands.items():
            t0 = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True)
            samples[key].append(time.perf_counter() - t0)
    bare = statistics.median(samples["bare"])
    return {"bare_interpreter_ms": bare * 1e3} | {f"{k}_over_bare_ms": (statistics.median(v) - bare) * 1e3 for k, v in samples.items() if k != "bare"}
