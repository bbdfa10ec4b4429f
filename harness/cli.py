"""Commands of the harnesses that drive several services: `srs demo` (the thesis experiments end to end) and
`srs bench fetch` (randomised fetch trials). Imports only click and stdlib at module level."""

from __future__ import annotations

import os
from pathlib import Path

import click

from shared.zenoh_cli import ZenohOptions, zenoh_options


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
@click.option("--trials", default=200, show_default=True, help="randomised fetch trials, spread over the three maps")
@click.option("--seed", default=0, show_default=True, help="seed of the placements and of each trial's noise")
@click.option("--samples", default=1000, show_default=True, help="base poses the sampling placer tries per grounding")
def bench_fetch(trials: int, seed: int, samples: int) -> None:
    """Grasp success of our grounding against the SRS code's circle, a naive stand-off and a sampling placer."""
    from rich.console import Console
    from rich.progress import Progress

    from harness.fetch_trials import (
        METHODS,
        make_trials,
        run_trials,
        summarise,
        table,
    )
    from shared.bench import emit

    with Progress() as progress:
        placing = progress.add_task("placing objects", total=trials)
        chosen = make_trials(trials, seed, lambda: progress.advance(placing))
        running = progress.add_task("running trials", total=trials * len(METHODS))
        outcomes = run_trials(chosen, METHODS, samples, lambda: progress.advance(running))
    figures = summarise(outcomes)
    Console().print(table(figures))
    emit("fetch", figures)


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


commands: list[click.Command] = [demo]
benches: list[click.Command] = [bench_fetch, bench_scale]
