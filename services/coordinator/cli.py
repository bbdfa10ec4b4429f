"""The coordinator's command: `srs fetch OBJECT --env MAP` runs a fetch task on a running system and shows it
live. Imports only click and stdlib at module level."""

from __future__ import annotations

import click

from shared.zenoh_cli import ZenohOptions, zenoh_options


@click.command("fetch")
@click.argument("obj", metavar="OBJECT")
@click.option("--env", "env", required=True, help="Map the task runs in (ipa-kitchen, milan-home, salford-house).")
@click.option("--scenario", default="", help="Shipped scenario to reset for (exp1, exp2, exp3); default: one made from the map.")
@click.option("--reset/--no-reset", default=True, show_default=True, help="Reset sim and KB first, or use the running system as it is.")
@click.option("--approach", type=click.Choice(["region", "pose"]), default="region", show_default=True,
              help="Drive into the grounded base region, or to the exact optimal pose.")
@click.option("--priority", default=0, show_default=True, help="A higher priority preempts the running task.")
@click.option("--robot", default=None, help="In a fleet: the robot to give the task to (its coordinator/ROBOT).")
@zenoh_options()
def fetch(obj: str, env: str, scenario: str, reset: bool, approach: str, priority: int, robot: str | None,
          zenoh: ZenohOptions) -> None:
    """Fetch OBJECT for the user: show each step live, then a summary (steps, sim time, outcome); exit 0 only on success."""
    from services.coordinator.remote_fetch import fetch as run_fetch
    from shared.messages.coordinator import StartRequest

    run_fetch(zenoh, StartRequest(obj, env=env, scenario=scenario, reset=reset, approach=approach, priority=priority),  # type: ignore[arg-type]
              robot)


commands: list[click.Command] = [fetch]
