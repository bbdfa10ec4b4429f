"""`srs queue`: what a robot has to do before it is free, from its coordinator's `queue` (the running or paused
task first, then the queued ones in the order they will run), for the home's robot or each robot of a fleet."""

from __future__ import annotations

import click
import zenoh
from rich.console import Console
from rich.table import Table

from shared.liveliness import alive_services
from shared.messages.coordinator import QueuedTask, QueueReply, QueueRequest
from shared.rpc import Client, RpcError
from shared.zenoh_cli import ZenohOptions

QUEUE_TIMEOUT_S = 10.0
Queues = dict[str, list[QueuedTask] | str]
"""Coordinator name -> its tasks, or why it did not say."""


def coordinators(session: zenoh.Session, robot: str | None) -> list[str]:
    """The coordinators to ask: `robot`'s, else the home's one, else every fleet robot's; a one-line ClickException
    when none (or not `robot`'s) is running."""
    alive = alive_services(session)
    fleet = sorted(s for s in alive if s.startswith("coordinator/"))
    if robot is not None:
        if f"coordinator/{robot}" not in alive:
            running = ", ".join(s.partition("/")[2] for s in fleet) or "none"
            raise click.ClickException(f"robot {robot!r} has no coordinator running (fleet robots running: {running})")
        return [f"coordinator/{robot}"]
    if "coordinator" in alive:
        return ["coordinator"]
    if not fleet:
        raise click.ClickException("no coordinator is running (start the system with `srs up`)")
    return fleet


def queues(client: Client, names: list[str]) -> Queues:
    """Each coordinator's tasks, or the one-line reason it did not answer."""
    out: Queues = {}
    for name in names:
        try:
            out[name] = client.call(name, "queue", QueueRequest(), QueueReply, QUEUE_TIMEOUT_S).tasks
        except RpcError as exc:
            out[name] = f"{exc.code}: {exc.message}"
    return out


def queue_table(found: Queues) -> Table:
    """One row per task (robot, place in line, id, object, map, priority, state and what last stopped it under it,
    as srs status says), a robot with nothing to do or
    that did not answer as one row saying so."""
    table = Table(title="robot queues", title_justify="left")
    for column in ("robot", "#", "task", "object", "map", "priority", "state"):
        table.add_column(column, justify="right" if column in ("#", "priority") else "left")
    for name, tasks in found.items():
        robot = name.partition("/")[2] or "(home)"
        if isinstance(tasks, str):
            table.add_row(robot, "", "", "", "", "", f"[red]no answer: {tasks}[/red]")
            continue
        if not tasks:
            table.add_row(robot, "", "", "", "", "", "idle")
        waiting = 0
        for task in tasks:
            waiting += task.state == "queued"
            state = task.state + (f", taken up after: {task.interrupted}" if task.interrupted else "")
            table.add_row(robot, str(waiting) if task.state == "queued" else "now", task.task_id, task.request.obj,
                          task.request.env or task.request.scenario or "-", str(task.request.priority), state)
    return table


def show_queue(zenoh_options: ZenohOptions, robot: str | None) -> None:
    """Print the queues; exit 1 when a coordinator asked did not answer."""
    session = zenoh_options.open_client()
    try:
        client = Client(session, "cli")
        try:
            found = queues(client, coordinators(session, robot))
        finally:
            client.close()
    finally:
        session.close()
    Console().print(queue_table(found))
    if any(isinstance(t, str) for t in found.values()):
        raise SystemExit(1)
