"""`srs bench planner`: ours and pyperplan side by side on the same IPC tasks and searches (A* +
h_max, greedy best-first + h_FF), each timed from PDDL files to a plan inside a forked child so a
slow run can be cut off; plus the fetch task's planning latency.  Both planners are imported
before forking, so no run pays for imports, and the bench's heap is frozen out of the garbage collector first, so
no run pays for a collection walking the parent's objects (3-5 ms on a task of 1-2 ms).  Tasks pyperplan cannot read (equality, action
costs, ADL) are marked unsupported for it, not cut off.  Fast Downward (`fd.py`) is the anchor."""

from __future__ import annotations

import gc
import logging
import multiprocessing as mp
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pyperplan.planner import HEURISTICS, SEARCHES, search_plan

from services.planner.fetch import DOMAIN_FILE, distances, fetch_domain, plan_fetch
from services.planner.ipc import PYPERPLAN_DOMAINS, task_paths
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import SEARCHES as OUR_SEARCHES
from services.planner.planner import solve
from services.planner.search import Limits
from services.planner.sexpr import read_file
from shared.environment import load_environment
from shared.messages.planner import SearchName

PYPERPLAN_SEARCH = {"astar": ("astar", "hmax"), "gbfs": ("gbf", "hff")}
FETCH_OBJECTS = {"item": ["MilkBox0"], "workspace": ["Dishwasher0", "Table0", "Fridge0", "Sink0"], "place": ["home", "order", "charging"]}
"""The KB's usual start state for 'get milk'."""


def fetch_positions() -> dict[str, tuple[float, float]]:
    """Where the fetch task's workspaces and places are on the IPA kitchen map, as the KB gives them."""
    env = load_environment("ipa-kitchen")
    return {f.name: (f.x, f.y) for f in env.furniture} | {p.name: (p.x, p.y) for p in env.places}


@dataclass(frozen=True, slots=True)
class Run:
    """Median seconds over the repeats, the plan length and cost; None fields when the run was cut
    off or, with `error` set, when the planner refused the task."""

    seconds: float | None
    length: int | None
    cost: int | None = None
    error: str = ""


def ours(domain_file: Path, problem_file: Path, search: SearchName) -> tuple[int, int]:
    """Parse, ground and solve with our planner; the plan length and cost."""
    domain = parse_domain(read_file(domain_file))
    problem = parse_problem(read_file(problem_file), domain)
    plan = solve(problem, search, Limits(time_s=3600.0, memory_mb=1e6))
    return len(plan.steps), plan.cost


def pyperplan(domain_file: Path, problem_file: Path, search: SearchName) -> tuple[int, int]:
    """Parse, ground and solve with pyperplan's own search and heuristic; the plan length (its
    cost too: pyperplan knows no action costs)."""
    logging.disable(logging.CRITICAL)
    name, heuristic = PYPERPLAN_SEARCH[search]
    solution = search_plan(str(domain_file), str(problem_file), SEARCHES[name], HEURISTICS[heuristic])
    if solution is None:
        raise RuntimeError(f"pyperplan found no plan for {problem_file}")
    return len(solution), len(solution)


Solver = Callable[[Path, Path, SearchName], tuple[int, int]]


def _child(solver: Solver, args: tuple[Path, Path, SearchName], repeat: int, conn: mp.connection.Connection) -> None:
    """Run the solver up to `repeat` times (stopping once the runs add up to a second), sending
    (CPU seconds, plan length) after each run and None at the end; CPU time, not wall time, so
    other load on the machine does not skew the ratios."""
    spent = 0.0
    for _ in range(repeat):
        t0 = time.process_time()
        try:
            length, cost = solver(*args)
        except Exception as exc:  # a planner refusing a task is reported, not fatal
            conn.send(f"{type(exc).__name__}: {exc}".splitlines()[0][:120])
            break
        seconds = time.process_time() - t0
        conn.send((seconds, length, cost))
        spent += seconds
        if spent > 1.0:
            break
    conn.send(None)


def timed(solver: Solver, domain_file: Path, problem_file: Path, search: SearchName, repeat: int, timeout_s: float) -> Run:
    """Run a solver in a forked child; a run that takes over `timeout_s` cuts the task off."""
    ctx = mp.get_context("fork")
    gc.freeze()  # the bench's own heap out of the child's collections: a fresh `srs plan` has no such heap to walk
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(solver, (domain_file, problem_file, search), repeat, child))
    proc.start()
    child.close()
    runs: list[tuple[float, int, int]] = []
    cut_off = False
    error = ""
    while True:
        if not parent.poll(timeout_s):
            cut_off = True
            break
        message = parent.recv()
        if message is None:
            break
        if isinstance(message, str):
            error = message
            continue
        runs.append(message)
    if proc.is_alive():
        proc.kill()
    proc.join()
    if cut_off or not runs:
        return Run(None, None, None, error)
    return Run(statistics.median(r[0] for r in runs), runs[-1][1], runs[-1][2])


def fetch_latencies(n: int) -> list[float]:
    """Seconds to plan 'get milk' from the KB's usual start state with the map's positions (one
    plan per candidate, the cheapest kept), n times in this process (the domain is parsed once
    beforehand, as the service does when it starts)."""
    fetch_domain()
    objects = FETCH_OBJECTS
    positions = fetch_positions()
    atoms = [["robot-at", "home"], ["gripper-empty"], ["user-at", "order"]] + [["candidate", "MilkBox0", w] for w in objects["workspace"]]
    samples = []
    for _ in range(n):
        t0 = time.perf_counter()
        plan_fetch("MilkBox0", objects, atoms, "astar", Limits(), positions)
        samples.append(time.perf_counter() - t0)
    return samples


def children_cpu() -> float:
    """CPU seconds (user + system) used so far by this process's finished children."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def startup_overheads(runs: int) -> dict[str, float]:
    """Median milliseconds that `srs plan --help` and a small `srs plan` (gripper task 1) take
    beyond the bare interpreter, all three started as fresh processes in this run: CPU time (steady
    on a loaded machine) and wall time.  Byte code is cached in a temporary directory even where
    PYTHONDONTWRITEBYTECODE is set, as an installed package has it, and one untimed round fills it."""
    srs = [sys.executable, "-m", "shared.cli"]
    ((dom, prob),) = task_paths("gripper", [1])
    commands = {"bare": [sys.executable, "-c", "pass"], "plan_help": [*srs, "plan", "--help"], "plan_small": [*srs, "plan", "--domain", str(dom), "--problem", str(prob)]}
    cpu: dict[str, list[float]] = {k: [] for k in commands}
    wall: dict[str, list[float]] = {k: [] for k in commands}
    with tempfile.TemporaryDirectory() as cache:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"} | {"PYTHONPYCACHEPREFIX": cache}
        for round_ in range(runs + 1):
            for key, argv in commands.items():
                c0, t0 = children_cpu(), time.perf_counter()
                subprocess.run(argv, check=True, capture_output=True, env=env)
                if round_:
                    wall[key].append(time.perf_counter() - t0)
                    cpu[key].append(children_cpu() - c0)
    out = {"bare_interpreter_cpu_ms": statistics.median(cpu["bare"]) * 1e3, "bare_interpreter_wall_ms": statistics.median(wall["bare"]) * 1e3}
    for kind, samples in (("cpu", cpu), ("wall", wall)):
        bare = statistics.median(samples["bare"])
        out |= {f"{k}_over_bare_{kind}_ms": (statistics.median(v) - bare) * 1e3 for k, v in samples.items() if k != "bare"}
    return out


@dataclass(frozen=True, slots=True)
class Row:
    """One task and search: pyperplan's, our and (optionally) Fast Downward's runs."""

    domain: str
    task: int
    search: SearchName
    pyperplan: Run
    ours: Run
    fd: Run | None

    def ratio(self, other: Run) -> float | None:
        """Another planner's time over ours, when both finished."""
        return other.seconds / self.ours.seconds if other.seconds and self.ours.seconds else None

    def pyperplan_cell(self) -> str:
        """pyperplan's time, 'unsupported' when it refused the task, 'cut off' past the timeout."""
        if self.pyperplan.error:
            return "unsupported"
        return "cut off" if self.pyperplan.seconds is None else f"{self.pyperplan.seconds * 1e3:.1f}"


def _median(values: list[float]) -> float | None:
    """The median, None for no values."""
    return statistics.median(values) if values else None


def summarise(rows: list[Row], timeout_s: float) -> dict[str, object]:
    """Per-domain and overall median ratios (pyperplan over ours, on the whole set and on the ten
    domains from pyperplan's tree; Fast Downward over ours when it ran), lengths, costs, cut-offs."""
    per_domain: dict[str, dict[str, dict[str, object]]] = {}
    cut_off: list[str] = []
    unsupported: dict[str, str] = {}
    for r in rows:
        name = f"{r.domain}/task{r.task:02d}/{r.search}"
        for who, run in (("pyperplan", r.pyperplan), ("ours", r.ours), ("fd", r.fd)):
            if run is not None and run.error:
                unsupported.setdefault(f"{r.domain}/{who}", run.error)
            elif run is not None and run.seconds is None:
                cut_off.append(f"{name}: {who} over {timeout_s:g} s")
    for d in dict.fromkeys(r.domain for r in rows):
        for s in OUR_SEARCHES:
            mine = [r for r in rows if r.domain == d and r.search == s]
            entry: dict[str, object] = {
                "median_ratio": _median([x for r in mine if (x := r.ratio(r.pyperplan)) is not None]),
                "len_ours": [r.ours.length for r in mine],
                "cost_ours": [r.ours.cost for r in mine],
                "len_pyperplan": [r.pyperplan.length for r in mine],
            }
            if any(r.fd for r in mine):
                entry |= {"fd_over_ours": _median([x for r in mine if r.fd and (x := r.ratio(r.fd)) is not None]), "len_fd": [r.fd.length if r.fd else None for r in mine], "cost_fd": [r.fd.cost if r.fd else None for r in mine]}
            per_domain.setdefault(d, {})[s] = entry
    figures: dict[str, object] = {"per_domain": per_domain, "cut_off": cut_off, "unsupported": unsupported}
    for key, subset in (("median_ratio", rows), ("median_ratio_pyperplan_set", [r for r in rows if r.domain in PYPERPLAN_DOMAINS])):
        figures[key] = {s: _median([x for r in subset if r.search == s and (x := r.ratio(r.pyperplan)) is not None]) for s in OUR_SEARCHES}
    if any(r.fd for r in rows):
        figures["median_fd_over_ours"] = {s: _median([x for r in rows if r.search == s and r.fd and (x := r.ratio(r.fd)) is not None]) for s in OUR_SEARCHES}
        small = [r for r in rows if r.ours.seconds is not None and r.ours.seconds < 0.1]
        figures["median_fd_over_ours_small_tasks"] = {s: _median([x for r in small if r.search == s and r.fd and (x := r.ratio(r.fd)) is not None]) for s in OUR_SEARCHES}
        figures["fd_faster_on"] = sorted({f"{r.domain}/{r.search}" for r in rows if (x := r.ratio(r.fd) if r.fd else None) is not None and x < 1})
    return figures


def fetch_problem_pddl() -> str:
    """The fetch task the latency benchmark plans, as PDDL with its travel costs (its first
    candidate: one of the problems the planner solves), so Fast Downward can be given the same task."""
    workspaces = " ".join(FETCH_OBJECTS["workspace"])
    locations = [*FETCH_OBJECTS["workspace"], *FETCH_OBJECTS["place"]]
    values = " ".join(f"(= (distance {a} {b}) {c})" for (_, a, b), c in (distances(locations, fetch_positions()) or {}).items())
    return (
        "(define (problem get-milk) (:domain fetch)\n"
        f"  (:objects MilkBox0 - item {workspaces} - workspace home order charging - place)\n"
        f"  (:init (robot-at home) (gripper-empty) (user-at order) (candidate MilkBox0 {FETCH_OBJECTS['workspace'][0]}) {values})\n"
        "  (:goal (delivered MilkBox0)) (:metric minimize (total-cost)))\n"
    )


def fetch_against_fd(ours_p50_ms: float, timeout_s: float) -> dict[str, float | None]:
    """Fast Downward's whole call (A* + h_max) on the fetch task, and its ratio to our p50."""
    from services.planner.fd import fd_run

    with tempfile.TemporaryDirectory() as work:
        problem = Path(work) / "get-milk.pddl"
        problem.write_text(fetch_problem_pddl())
        run = fd_run(DOMAIN_FILE, problem, "astar", timeout_s)
    fd_ms = run.seconds * 1e3 if run.seconds is not None else None
    return {"fd_ms": fd_ms, "fd_over_ours_p50": fd_ms / ours_p50_ms if fd_ms is not None else None}
