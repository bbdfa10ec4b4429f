"""The planner's commands: `srs plan` (solve PDDL files offline) and `srs bench planner`."""

from __future__ import annotations

import click

SEARCH_CHOICE = click.Choice(["astar", "gbfs"])


@click.command("plan")
@click.option("--domain", "domain_file", required=True, type=click.Path(exists=True, dir_okay=False), help="PDDL domain file.")
@click.option("--problem", "problem_file", required=True, type=click.Path(exists=True, dir_okay=False), help="PDDL problem file.")
@click.option("--search", default="astar", type=SEARCH_CHOICE, show_default=True, help="astar: A* + h_max (shortest); gbfs: greedy + h_FF (fast).")
@click.option("--time-limit", default=60.0, show_default=True, help="Seconds before giving up.")
@click.option("--memory-limit", default=2048.0, show_default=True, help="MB of memory growth before giving up.")
def plan_cmd(domain_file: str, problem_file: str, search: str, time_limit: float, memory_limit: float) -> None:
    """Solve a PDDL domain and problem offline and print the validated plan."""
    from services.planner.parser import parse_domain, parse_problem
    from services.planner.planner import solve
    from services.planner.search import Limits, NoPlan
    from services.planner.sexpr import PddlError, read_file

    try:
        domain = parse_domain(read_file(domain_file))
    except (PddlError, OSError) as exc:
        raise click.ClickException(f"{domain_file}: {exc}") from exc
    try:
        problem = parse_problem(read_file(problem_file), domain)
    except (PddlError, OSError) as exc:
        raise click.ClickException(f"{problem_file}: {exc}") from exc
    try:
        plan = solve(problem, search, Limits(time_limit, memory_limit))  # type: ignore[arg-type]
    except NoPlan as exc:
        raise click.ClickException(f"no solution: {exc}") from exc
    except PddlError as exc:
        raise click.ClickException(f"{problem_file}: {exc}") from exc
    for name, args in plan.steps:
        click.echo(f"({' '.join((name, *args))})")
    click.echo(f"; {len(plan.steps)} steps, cost {plan.cost}, {search}, {plan.expanded} expanded, {plan.seconds * 1e3:.1f} ms")


def _ms(seconds: float | None) -> str:
    """A table cell: milliseconds, or 'cut off' for a run stopped by the timeout."""
    return "cut off" if seconds is None else f"{seconds * 1e3:.1f}"


@click.command("planner")
@click.option("--tasks", default=3, show_default=True, help="The first N tasks of each IPC domain.")
@click.option("--domains", default="", help="Comma-separated IPC domains (default: all).")
@click.option("--repeat", default=3, show_default=True, help="Timed runs per solver and task (median kept; one when a run takes over 1 s).")
@click.option("--timeout", default=60.0, show_default=True, help="Seconds per run before a solver is cut off on a task.")
@click.option("--fetch-runs", default=200, show_default=True, help="Timed plans of the fetch task.")
@click.option("--startup-runs", default=10, show_default=True, help="Fresh processes timed for the start-up overhead.")
@click.option("--against", "against", type=click.Choice(["pyperplan", "fd"]), multiple=True, default=("pyperplan",), show_default=True, help="Also run Fast Downward (whole calls) with 'fd'; repeatable.")
def bench_planner(tasks: int, domains: str, repeat: int, timeout: float, fetch_runs: int, startup_runs: int, against: tuple[str, ...]) -> None:
    """Ours vs pyperplan (and Fast Downward) on the same tasks and searches: per-domain median time ratios, plan lengths and costs."""
    import sys

    from rich.console import Console
    from rich.progress import track
    from rich.table import Table

    from services.planner import bench
    from services.planner.ipc import domains as ipc_domains
    from services.planner.ipc import task_numbers, task_paths
    from services.planner.planner import SEARCHES
    from shared.bench import emit, percentiles

    with_fd = "fd" in against
    if with_fd:
        from services.planner import fd

        if fd.driver() is None:
            raise click.ClickException("--against fd needs the up-fast-downward wheel (pip install 'up-fast-downward>=1.0')")
    chosen = domains.split(",") if domains else ipc_domains()
    unknown = sorted(set(chosen) - set(ipc_domains()))
    if unknown:
        raise click.ClickException(f"unknown IPC domain(s) {', '.join(unknown)}; shipped: {', '.join(ipc_domains())}")
    cases = [(d, n, s) for d in chosen for n in task_numbers(d)[:tasks] for s in SEARCHES]
    columns = ["domain", "task", "search", "pyperplan ms", "ours ms", "ratio"] + (["FD ms", "FD/ours"] if with_fd else []) + ["len py", "len ours", "cost ours"] + (["len FD", "cost FD"] if with_fd else [])
    table = Table(*columns)
    rows: list[bench.Row] = []
    for d, n, s in track(cases, description="planning"):
        ((dom, prob),) = task_paths(d, [n])
        row = bench.Row(d, n, s, bench.timed(bench.pyperplan, dom, prob, s, repeat, timeout), bench.timed(bench.ours, dom, prob, s, repeat, timeout), fd.fd_run(dom, prob, s, timeout) if with_fd else None)
        rows.append(row)
        cells = [d, str(n), s, row.pyperplan_cell(), _ms(row.ours.seconds), _ratio(row.ratio(row.pyperplan))]
        cells += [_ms(row.fd.seconds), _ratio(row.ratio(row.fd))] if row.fd else []
        cells += [str(row.pyperplan.length), str(row.ours.length), str(row.ours.cost)]
        cells += [str(row.fd.length), str(row.fd.cost)] if row.fd else []
        table.add_row(*cells)
    Console(width=None if sys.stdout.isatty() else 200).print(table)
    figures = bench.summarise(rows, timeout)
    fetch_plan = percentiles(bench.fetch_latencies(fetch_runs))
    figures["fetch_plan"] = fetch_plan
    if with_fd:
        figures["fetch_fd"] = bench.fetch_against_fd(fetch_plan["p50_ms"], timeout)
    figures["startup"] = bench.startup_overheads(startup_runs)
    emit("planner", figures | {"repeat": repeat, "timeout_s": timeout})


def _ratio(value: float | None) -> str:
    """A table cell: a ratio, or '-' when one side has no time."""
    return "-" if value is None else f"{value:.1f}"


commands: list[click.Command] = [plan_cmd]
benches: list[click.Command] = [bench_planner]
