"""The coordinator's commands: `srs fetch OBJECT --env MAP` runs a fetch task on a running system and shows it
live; `srs demo` runs the thesis experiments end to end. Imports only click and stdlib at module level."""

from __future__ import annotations

import os
from pathlib import Path

import click


@click.command("fetch")
@click.argument("obj", metavar="OBJECT")
@click.option("--env", "env", required=True, help="Map the task runs in (ipa-kitchen, milan-home, salford-house).")
@click.option("--scenario", default="", help="Shipped scenario to reset for (exp1, exp2, exp3); default: one made from the map.")
@click.option("--reset/--no-reset", default=True, show_default=True, help="Reset sim and KB first, or use the running system as it is.")
@click.option("--approach", type=click.Choice(["region", "pose"]), default="region", show_default=True,
              help="Drive into the grounded base region, or to the exact optimal pose.")
@click.option("--priority", default=0, show_default=True, help="A higher priority preempts the running task.")
@click.option("--connect", default=None, help="Router endpoint (default tcp/127.0.0.1:7447).")
def fetch(obj: str, env: str, scenario: str, reset: bool, approach: str, priority: int, connect: str | None) -> None:
    """Fetch OBJECT for the user: show each step live, then a summary (steps, sim time, outcome); exit 0 only on success."""
    from services.coordinator.remote_fetch import fetch as run_fetch
    from shared.messages.coordinator import StartRequest

    run_fetch(connect, StartRequest(obj, env=env, scenario=scenario, reset=reset, approach=approach, priority=priority))  # type: ignore[arg-type]


@click.command("demo")
@click.option("--experiment", type=click.Choice(["1", "2", "3", "all"]), default="all", show_default=True,
              help="Thesis experiment of SPEC 6 to run (1: milk on the dishwasher, 2: on the table, 3: medicine on the shelf).")
@click.option("--connect", default=None, help="Use the system running behind this router instead of starting one.")
@click.option("--listen", default=None, help="Router endpoint of the set started here (default tcp/127.0.0.1:7447).")
@click.option("--data-root", type=click.Path(file_okay=False, path_type=Path), default=lambda: os.environ.get("SRS_DATA", "var"),
              show_default="var", help="Where service state, logs and pictures go.")
@click.option("--log", "log_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="MCAP log of the set started here (default <data-root>/logs/demo-<time>.mcap).")
@click.option("--ready-timeout", default=120.0, show_default=True, help="Seconds to wait for every service.")
def demo(experiment: str, connect: str | None, listen: str | None, data_root: Path, log_file: Path | None, ready_timeout: float) -> None:
    """Run thesis experiments end to end, print them beside the thesis, draw them; exit 0 only if every object reached the tray."""
    from services.coordinator.experiments.demo import experiment_numbers, run_demo

    try:
        code = run_demo(experiment_numbers(experiment), connect, listen, data_root, log_file, data_root / "demo", ready_timeout)
    except TimeoutError as exc:
        raise click.ClickException(str(exc)) from exc
    raise SystemExit(code)


commands: list[click.Command] = [fetch, demo]
