"""Commands of the harnesses that drive several services: `srs demo` (the thesis experiments end to end) and
`srs bench fetch` (randomised fetch trials). Imports only click and stdlib at module level."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import click

from shared.zenoh_cli import ZenohOptions, zenoh_options

if TYPE_CHECKING:
    from rich.console import Console


@click.command("demo")
@click.option("--experiment", type=click.Choice(["1", "2", "3", "all"]), default="all", show_default=True,
              help="Thesis experiment (Ch. 6) to run (1: milk on the dishwasher, 2: on the table, 3: medicine on the shelf).")
@zenoh_options(listen=True, connect_default=None,
               connect_help="Use the system running behind this router instead of starting one.",
               listen_help="Router endpoint of the set started here.")
@click.option("--data-root", type=click.Path(file_okay=False, path_type=Path), default=lambda: os.environ.get("SRS_DATA", "var"),
              show_default="var", help="Where service state, logs and pictures go.")
@click.option("--log", "log_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="MCAP log of the set started here (default <data-root>/logs/demo-<time>.mcap).")
@click.option("--ready-timeout", default=120.0, show_default=True, help="Seconds to wait for every service.")
def demo(experiment: str, zenoh: ZenohOptions, connect_given: bool, data_root: Path, log_file: Path | None, ready_timeout: float) -> None:
    """Run thesis experiments end to end, print them beside the thesis, draw them; exit 0 only if every object reached the tray."""
    from harness.experiments.demo import experiment_numbers, run_demo

    try:
        code = run_demo(experiment_numbers(experiment), zenoh, connect_given, data_root, log_file, data_root / "demo", ready_timeout)
    except TimeoutError as exc:
        raise click.ClickException(str(exc)) from exc
    raise SystemExit(code)


@click.command("fetch")
@click.option("--world", type=click.Choice(["thesis", "hard"]), default="thesis", show_default=True,
              help="thesis: a milk box alone on a surface, the thesis's sensor errors; hard: clutter around it and errors up to 5 / 3 cm")
@click.option("--trials", default=None, type=click.IntRange(1), help="randomised fetch trials, spread over the three maps [default: 200 thesis, 30 hard]")
@click.option("--seed", default=0, show_default=True, help="seed of the placements and of each trial's noise")
@click.option("--samples", default=1000, show_default=True, help="base poses the sampling placer tries per grounding")
@click.option("--trials-file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="run the trials saved in this file (by --save-trials) instead of drawing new ones")
@click.option("--save-trials", type=click.Path(dir_okay=False, path_type=Path), default=None, help="write the trials run to this file")
@click.option("--save-scenarios", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="write each trial as a scenario file (fetch-N.json) into this folder, for srs fetch --scenario-file")
@click.option("--people/--no-people", default=True, show_default=True,
              help="hard world: 1 or 2 people walk routes through the home, past the target, during each trial")
@click.option("--pictures", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="draw one failed trial per failure category of ours into this folder")
@click.option("--outcomes", "outcomes_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="write each outcome to this file as it is known (JSON lines) and take the trials finished in it instead of running them again: a run stopped goes on where it was")
@click.option("--minutes", default=None, type=click.FloatRange(min=0.0, min_open=True),
              help="begin no trial after this many minutes; the figures are those of the trials finished (every method on each)")
@click.option("--jobs", default=1, show_default=True, type=click.IntRange(1),
              help="run this many trials side by side, each in its own worker process (one per core is the most that helps)")
@click.option("--summarise", is_flag=True,
              help="run no trial: print the table and figures (and --pictures) of the trials finished in --outcomes FILE")
@click.option("--methods", "method_names", default=None, metavar="NAME,NAME,...",
              help="run (or summarise) only these methods, each on every trial, e.g. ours,srs [default: every method; a wrong name lists them]")
def bench_fetch(world: str, trials: int | None, seed: int, samples: int, trials_file: Path | None, save_trials: Path | None,
                save_scenarios: Path | None, people: bool, pictures: Path | None, outcomes_file: Path | None, minutes: float | None,
                jobs: int, summarise: bool, method_names: str | None) -> None:
    """Grasp success of our grounding against the SRS code's circle, a naive stand-off and a sampling placer."""
    import math
    import sys

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from harness.fetch_trials import HARD_TARGETS, METHODS, TARGETS, finished, make_trials, run_trials, table
    from harness.fetch_trials import summarise as figures_of
    from harness.hard_world import append_outcome, load_outcomes, load_trials, make_hard_trials
    from harness.hard_world import save_scenarios as write_scenarios
    from harness.hard_world import save_trials as write_trials
    from shared.bench import emit

    methods = METHODS if method_names is None else tuple(x.strip() for x in method_names.split(",") if x.strip())
    unknown = [x for x in methods if x not in METHODS]
    if unknown or not methods:
        raise click.BadParameter(f"{', '.join(unknown) or 'none given'}: the methods are {', '.join(METHODS)}", param_hint="--methods")
    if summarise and outcomes_file is None:
        raise click.UsageError("--summarise reads the outcomes of a run: give it --outcomes FILE")
    count = trials or (200 if world == "thesis" else 30)
    until = math.inf if minutes is None else time.monotonic() + 60.0 * minutes
    try:
        done = load_outcomes(outcomes_file) if outcomes_file is not None else []
    except ValueError as exc:
        raise click.ClickException(str(exc)) from exc
    record = (lambda o: append_outcome(o, outcomes_file)) if outcomes_file is not None else (lambda o: None)
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    chosen = None
    with Progress(*columns, speed_estimate_period=600.0) as progress:
        if trials_file is not None:
            try:
                chosen = load_trials(trials_file)
            except ValueError as exc:
                raise click.ClickException(str(exc)) from exc
        elif not summarise or pictures is not None:
            placing = progress.add_task("placing objects", total=count)
            tick = lambda: progress.advance(placing)
            chosen = make_trials(count, seed, tick) if world == "thesis" else make_hard_trials(count, seed, tick, people)
        if save_trials is not None and chosen is not None:
            write_trials(chosen, save_trials)
        if save_scenarios is not None and chosen is not None:
            write_scenarios(chosen, save_scenarios)
        if summarise:
            outcomes = finished(done, methods)
        else:
            assert chosen is not None
            already = len({o.trial for o in finished(done, methods)} & {t.index for t in chosen})
            running = progress.add_task(f"running trials ({jobs} at a time)", total=len(chosen), completed=already)
            ticker = trial_ticker(progress.console, lambda: progress.advance(running), len(chosen), already)
            outcomes = run_trials(chosen, methods, samples, ticker, done, record, until, jobs)
            if outcomes_file is not None:  # what every run on the file finished, this one's and any beside it
                outcomes = finished(load_outcomes(outcomes_file), methods)
    if not outcomes:
        raise click.ClickException(f"no trial in {outcomes_file} has been finished by every method" if summarise else
                                   f"no trial finished within {minutes:g} minutes")
    figures = figures_of(outcomes, TARGETS if world == "thesis" else HARD_TARGETS)
    figures["world"] = world
    if chosen is not None:
        figures["trials_drawn"] = len(chosen)
    if pictures is not None and chosen is not None:
        from harness.failure_pictures import draw_failures

        figures["pictures"] = [str(p) for p in draw_failures(chosen, outcomes, pictures)]
    Console(width=None if sys.stdout.isatty() else 200).print(table(figures))  # a log file gets the whole table, not 80 columns
    emit("fetch", figures)


def trial_ticker(console: Console, advance: Callable[[], None], total: int, already: int) -> Callable[[], None]:
    """What to call after each trial: advance the progress bar and, when the output is not a terminal (a log file,
    where the bar does not show), print a line with the trials done of the total, the time so far and the ETA."""
    started, done = time.monotonic(), already

    def tick() -> None:
        nonlocal done
        done += 1
        advance()
        if not console.is_terminal:
            console.print(progress_line(done, total, done - already, time.monotonic() - started), highlight=False)

    return tick


def progress_line(done: int, total: int, fresh: int, elapsed_s: float) -> str:
    """'12/300 trials, 4m10s elapsed, ETA 1h40m': the ETA from the pace of the `fresh` trials run in this session."""
    def clock(s: float) -> str:
        h, rest = divmod(round(s), 3600)
        return f"{h}h{rest // 60:02d}m" if h else f"{rest // 60}m{rest % 60:02d}s"

    eta = clock(elapsed_s / fresh * (total - done)) if fresh else "unknown"
    return f"{done}/{total} trials, {clock(elapsed_s)} elapsed, ETA {eta}"


@click.command("scale")
@click.option("--seconds", default=6.0, show_default=True, help="seconds of calls per (replicas, callers) cell")
@click.option("--kill-seconds", default=21.0, show_default=True, help="seconds of calls while a replica is killed every 5 s")
def bench_scale(seconds: float, kill_seconds: float) -> None:
    """grounding-grasp/ground with 1, 2, 4 replicas x 4, 16 callers: calls/s, p50/p99, speed-up; failures under kill -9."""
    import tempfile

    from harness.scale import bench_scale as run
    from shared.bench import emit

    with tempfile.TemporaryDirectory() as d:
        emit("scale", run(Path(d), seconds, kill_seconds))


@click.command("faults")
@click.option("--part", "parts", multiple=True, metavar="NAME",
              help="kill only this part (repeatable; default every one: kb, planner, grounding-grasp, grounding-scan, sim, "
                   "recorder, coordinator, coordinator-stop (a clean stop, SIGTERM), launcher)")
@click.option("--data-root", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="where the system's state, logs and MCAP log go (default: a temporary folder)")
def bench_faults(parts: tuple[str, ...], data_root: Path | None) -> None:
    """A fetch per part of the system with that part killed (kill -9; coordinator-stop: SIGTERM) mid-fetch: restart time, task
    outcome, time to outcome, records lost."""
    import sys
    import tempfile

    from rich.console import Console

    from harness.faults import PARTS, table
    from harness.faults import bench_faults as run
    from shared.bench import emit

    if unknown := [p for p in parts if p not in PARTS]:
        raise click.BadParameter(f"unknown part {', '.join(unknown)}; known: {', '.join(PARTS)}", param_hint="--part")
    console = Console(width=None if sys.stdout.isatty() else 180)
    with tempfile.TemporaryDirectory(prefix="srs-faults-") as tmp:
        figures = run(data_root or Path(tmp), tuple(parts) or PARTS, lambda part: console.print(f"[dim]killing {part}…[/dim]"))
    console.print(table(figures))
    emit("faults", figures)


@click.command("load")
@click.option("--seconds", default=30.0, show_default=True, type=click.FloatRange(min=0.5),
              help="seconds of calls per (callers, SPARQL off/on) cell")
@click.option("--callers", "caller_counts", default="1,4,16", show_default=True, metavar="N,N,...",
              help="how many grounding callers, and as many KB readers, in each cell")
@click.option("--rounds", default=3, show_default=True, type=click.IntRange(min=1),
              help="slices a cell's seconds are run in, without and with SPARQL taking turns (load drift hits both)")
def bench_load(seconds: float, caller_counts: str, rounds: int) -> None:
    """grounding-grasp/ground and kb/location_of under 1, 4, 16 callers each, without and with heavy SPARQL beside
    them: calls/s, p50/p99, errors, records lost; KB reads' p99 with SPARQL over without (target at most 2)."""
    import tempfile

    from rich.console import Console

    from harness.load import bench_load as run
    from harness.load import table
    from shared.bench import emit

    try:
        counts = tuple(int(c) for c in caller_counts.split(","))
    except ValueError:
        raise click.BadParameter(f"{caller_counts!r} is not a list of numbers such as 1,4,16", param_hint="--callers") from None
    if not counts or min(counts) < 1:
        raise click.BadParameter("every count must be at least 1", param_hint="--callers")
    with tempfile.TemporaryDirectory(prefix="srs-load-") as tmp:
        figures = run(Path(tmp), seconds, counts, rounds)
    Console(width=200).print(table(figures))
    emit("load", figures)



@click.command("fleet")
@click.option("--tasks", default=20, show_default=True, type=click.IntRange(1), help="fetch tasks, arriving at random (Poisson) sim times")
@click.option("--seed", default=0, show_default=True, help="seed of the objects' places and the arrival times")
@click.option("--robots", default="1,2,4", show_default=True, help="fleet sizes to run, the first is the baseline")
@click.option("--picture", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="draw every robot's track, one panel per fleet size, into this PNG")
def bench_fleet(tasks: int, seed: int, robots: str, picture: Path | None) -> None:
    """Fetch tasks in salford-house served by 1, 2 and 4 robots in one world: tasks per sim hour, time to deliver,
    robot-robot near misses (< 0.3 m) and collisions."""
    from rich.progress import Progress

    from harness.fleet import bench_fleet as run
    from shared.bench import emit

    try:
        counts = tuple(int(n) for n in robots.split(","))
    except ValueError as exc:
        raise click.BadParameter(f"comma-separated robot counts, got {robots!r}", param_hint="--robots") from exc
    if not counts or min(counts) < 1 or max(counts) > 4:
        raise click.BadParameter("each fleet has 1 to 4 robots", param_hint="--robots")
    with Progress() as progress:
        placing = progress.add_task("placing objects", total=tasks)
        serving = progress.add_task("serving tasks", total=tasks * len(counts))
        figures = run(tasks, seed, counts, lambda: progress.advance(serving), lambda: progress.advance(placing), picture)
    emit("fleet", figures)


commands: list[click.Command] = [demo]
benches: list[click.Command] = [bench_fetch, bench_scale, bench_faults, bench_load, bench_fleet]
