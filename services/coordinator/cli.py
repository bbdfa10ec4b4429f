"""The coordinator's command: `srs fetch OBJECT --env MAP` runs a fetch task on a running system and shows it
live. Imports only click and stdlib at module level."""

from __future__ import annotations

from pathlib import Path

import click

from shared.zenoh_cli import ZenohOptions, zenoh_options


@click.command("fetch")
@click.argument("obj", metavar="OBJECT")
@click.option("--env", "env", required=True, help="Map the task runs in (ipa-kitchen, milan-home, salford-house).")
@click.option("--scenario", default="", help="Shipped scenario to reset for (exp1, exp2, exp3); default: one made from the map.")
@click.option("--scenario-file", type=click.Path(dir_okay=False, exists=True, path_type=Path), default=None,
              help="Scenario file (JSON) to reset for, e.g. a hard-world trial from `srs bench fetch --save-scenarios`.")
@click.option("--profile", default="cob3", show_default=True,
              help="Robot profile the grounding uses: cob3 (the thesis's), sim (the simulated robot's, per grasp type).")
@click.option("--e-nav", type=click.FloatRange(0.0, 1.0), default=0.02, show_default=True, help="Navigation error (m) to ground for.")
@click.option("--e-obj", type=click.FloatRange(0.0, 1.0), default=0.005, show_default=True, help="Detection error (m) to ground for.")
@click.option("--reset/--no-reset", default=True, show_default=True, help="Reset sim and KB first, or use the running system as it is.")
@click.option("--approach", type=click.Choice(["region", "pose"]), default="region", show_default=True,
              help="Drive into the grounded base region, or to the exact optimal pose.")
@click.option("--priority", default=0, show_default=True, help="A higher priority preempts the running task.")
@click.option("--robot", default=None, help="In a fleet: the robot to give the task to (its coordinator/ROBOT).")
@zenoh_options()
def fetch(obj: str, env: str, scenario: str, scenario_file: Path | None, profile: str, e_nav: float, e_obj: float, reset: bool,
          approach: str, priority: int, robot: str | None, zenoh: ZenohOptions) -> None:
    """Fetch OBJECT for the user: show each step live, then a summary (steps, sim time, outcome); exit 0 only on success."""
    from services.coordinator.remote_fetch import fetch as run_fetch
    from shared.environment import read_scenario
    from shared.messages.coordinator import StartRequest

    try:
        inline = read_scenario(scenario_file) if scenario_file is not None else None
    except ValueError as exc:
        raise click.ClickException(str(exc)) from exc
    run_fetch(zenoh, StartRequest(obj, env=env, scenario=scenario, inline=inline, reset=reset, approach=approach,  # type: ignore[arg-type]
                                  priority=priority, profile=profile, e_nav=e_nav, e_obj=e_obj), robot)


@click.command("queue")
@click.option("--robot", default=None, help="In a fleet: only this robot's queue (default: every robot's).")
@zenoh_options()
def queue(robot: str | None, zenoh: ZenohOptions) -> None:
    """List what each robot has to do: its running (or paused) task, then the queued ones in the order they will run."""
    from services.coordinator.queue_view import show_queue

    show_queue(zenoh, robot)


commands: list[click.Command] = [fetch, queue]
