"""What `srs fetch` does: start a task on a running coordinator, follow its events live, cancel it on Ctrl-C,
and print the summary; the exit code says whether the object was delivered. A coordinator that restarts
meanwhile is waited for (its successor takes the task up and answers for it)."""

from __future__ import annotations

import math
import queue
from typing import TypeVar

import click
import msgspec
import zenoh
from rich.console import Console
from rich.live import Live

from services.coordinator.fetch_display import live_view, summary
from shared.dispatch import Load, earliest_finish
from shared.environment import load_environment
from shared.geometry import Point2, Point3D
from shared.keys import topic_key
from shared.liveliness import alive_services
from shared.messages.coordinator import (
    FetchResult,
    QueueReply,
    QueueRequest,
    StartReply,
    StartRequest,
    StepRecord,
    TaskEvent,
    TaskRequest,
    TaskStatus,
)
from shared.messages.kb import LocationRequest, ObjectInfo
from shared.messages.sim import EstimateReply, EstimateRequest, SimState, StateRequest
from shared.rpc import Client, RpcError
from shared.zenoh_cli import ZenohOptions

USER = "order"
"""The place a fetch delivers to (the planner's fetch domain hands over at `order`)."""
POLL_S = 1.0
RESTART_WAIT_S = 30.0
"""How long a status question waits for a restarting coordinator."""
T = TypeVar("T")


def run_task(session: zenoh.Session, request: StartRequest, console: Console, caller: str = "cli",
             robot: str | None = None) -> FetchResult:
    """Start a task on the coordinator (of `robot`, in a fleet) and show its steps live until it ends (Ctrl-C
    cancels it)."""
    events: queue.Queue[TaskEvent] = queue.Queue()
    decode = msgspec.json.Decoder(TaskEvent).decode
    coordinator = f"coordinator/{robot}" if robot else "coordinator"
    subscriber = session.declare_subscriber(topic_key(coordinator, "events"), lambda s: events.put(decode(s.payload.to_bytes())))
    client = Client(session, caller, aliases={"coordinator": coordinator}, restart_wait_s=RESTART_WAIT_S)
    try:
        reply = _call(client, "start", request, StartReply)
        if reply.queue_position:
            console.print(f"task {reply.task_id} is queued at position {reply.queue_position}"
                          f"{f' on robot {robot}' if robot else ''}: it starts when the tasks before it have ended")
        return _follow(client, reply.task_id, events, console)
    finally:
        subscriber.undeclare()


def choose_robot(session: zenoh.Session, request: StartRequest) -> tuple[str, float] | None:
    """In a fleet (robots' coordinators alive, no home coordinator): the robot that would finish the fetch first
    (shared/dispatch.py), its queue included, and in how many sim seconds (inf when no estimate could be had);
    None in a one-robot home."""
    alive = alive_services(session)
    robots = sorted(s.partition("/")[2] for s in alive if s.startswith("coordinator/"))
    if "coordinator" in alive or not robots:
        return None
    client = Client(session, "cli")
    try:
        return _soonest(client, request, robots)
    finally:
        client.close()


def _soonest(client: Client, request: StartRequest, robots: list[str]) -> tuple[str, float]:
    """The robot of `robots` that would finish `request` first and its estimate: each robot's queue (the running
    task from where the robot is, the queued ones from the user, where each ends) and then the new fetch, each
    estimated by the robot's own simulator on its navigation grid."""
    try:
        env = load_environment(request.env)
        user = env.place(USER)
        obj = _where(client, request)
    except (ValueError, KeyError, RpcError):
        return robots[0], math.inf  # the start will say what is wrong
    loads: dict[str, Load] = {}
    for r in robots:
        try:
            pose = client.call(f"sim/{r}", "state", StateRequest(), SimState, timeout=5.0).pose
            queue = client.call(f"coordinator/{r}", "queue", QueueRequest(), QueueReply, timeout=5.0).tasks
            here, busy_s = (pose.x, pose.y), 0.0
            for k, task in enumerate(queue):
                start = here if k == 0 and task.state != "queued" else (user.x, user.y)
                busy_s += _estimate(client, r, _where(client, task.request), task.request.profile, start)
        except (RpcError, KeyError, ValueError):
            continue  # a robot that cannot say is not given the task
        loads[r] = Load(busy_s, (user.x, user.y) if queue else here)
    if not loads:
        return robots[0], math.inf
    return earliest_finish(loads, lambda r, start: _estimate(client, r, obj, request.profile, start))


def _where(client: Client, request: StartRequest) -> Point3D:
    """Where the task's object is (z: its altitude): where the map puts it on a reset, else where the KB believes."""
    if request.reset and request.env:
        env = load_environment(request.env)
        obj = next((o for o in env.objects if o.name == request.obj), None)
        if obj is not None:
            return Point3D(obj.x, obj.y, env.piece(obj.parent).h + obj.h / 2)
    return client.call("kb", "location_of", LocationRequest(request.obj), ObjectInfo, timeout=10.0).location


def _estimate(client: Client, robot: str, obj: Point3D, profile: str, start: tuple[float, float]) -> float:
    """Robot `robot`'s simulator's estimate of a fetch of `obj` from `start` (sim seconds; inf if it has no way)."""
    reply = client.call(f"sim/{robot}", "estimate", EstimateRequest(obj, profile, Point2(*start), USER), EstimateReply, timeout=10.0)
    return reply.seconds if reply.seconds is not None else math.inf


def fetch(zenoh: ZenohOptions, request: StartRequest, robot: str | None = None) -> None:
    """Run one fetch task to its end, showing it (in a fleet without `robot`, on the robot choose_robot picks);
    exit 1 unless it succeeded."""
    console = Console()
    session = zenoh.open_client()
    try:
        if robot is None and (chosen := choose_robot(session, request)) is not None:
            robot, finish = chosen
            console.print(f"giving the task to robot {robot}" + (f" (done in about {finish:.0f} s of sim time, its queue included)"
                                                                if math.isfinite(finish) else ""))
        result = run_task(session, request, console, robot=robot)
    finally:
        session.close()
    console.print()
    console.print(summary(result))
    if result.outcome != "succeeded":
        raise SystemExit(1)


def _follow(client: Client, task_id: str, events: queue.Queue[TaskEvent], console: Console) -> FetchResult:
    """Show the task's steps as its events arrive (asking its status when none come) until it ends."""
    steps: list[StepRecord] = []
    active, state = "", "running"
    result: FetchResult | None = None
    with Live(live_view(task_id, steps, active, state), refresh_per_second=8, console=console) as live:
        try:
            while result is None:
                try:
                    event = events.get(timeout=POLL_S)
                except queue.Empty:
                    status = _call(client, "status", TaskRequest(task_id), TaskStatus)
                    steps, active, state, result = list(status.steps), status.active, status.state, status.result
                    if status.queue_position:
                        state = f"queued (position {status.queue_position})"
                else:
                    if event.task_id != task_id:
                        continue
                    state, result = event.state, event.result
                    if event.kind == "enter":
                        active = event.path
                    elif event.step is not None and event.step.index > len(steps):
                        steps.append(event.step)
                live.update(live_view(task_id, steps, active, state))
        except KeyboardInterrupt:
            status = _call(client, "cancel", TaskRequest(task_id), TaskStatus)
            if status.result is None:
                raise click.ClickException(f"task {task_id} did not stop after its cancel") from None
            result = status.result
            live.update(live_view(task_id, list(status.steps), status.active, status.state))
    return result


def _call(client: Client, method: str, request: msgspec.Struct, reply_type: type[T]) -> T:
    """Call the coordinator, turning an RPC failure into a one-line CLI error."""
    try:
        return client.call("coordinator", method, request, reply_type, timeout=10.0)
    except RpcError as exc:
        raise click.ClickException(f"coordinator {method}: {exc.code}: {exc.message}") from exc
