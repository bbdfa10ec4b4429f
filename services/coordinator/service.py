"""The coordinator as a service "coordinator": start a fetch task (returns its id and, when the robot is busy, its
place in the queue), status, queue (what the robot has to do), pause, resume and cancel; every task's events are published on srs/v1/coordinator/events and as log lines on
viz/log, both logged on the simulator's timeline (the clock of its latest state). Every task is kept on disk (tasks/ in the service's
state directory): a coordinator restarted after a crash, or after a clean stop (which leaves its running task
saved as interrupted), answers for them, takes up the one that was running and keeps the queue."""

from __future__ import annotations

from services.coordinator.scheduler import KEPT_TASKS, Scheduler
from services.coordinator.task_store import TaskStore
from services.coordinator.viz import event_log
from shared.keys import WORLD_TOPIC, topic_key
from shared.messages import foxglove as fg
from shared.messages.coordinator import (
    QueueReply,
    QueueRequest,
    StartReply,
    StartRequest,
    TaskEvent,
    TaskRequest,
    TaskStatus,
)
from shared.rpc import MAX_REQUEST_BYTES
from shared.service import ServiceContext
from shared.viz.clock import SimClock


def build(ctx: ServiceContext) -> None:
    """Create the scheduler and register its methods."""
    clock = SimClock(ctx.session, topic_key(ctx.client.aliases.get("sim", "sim"), WORLD_TOPIC))  # its robot's sim
    ctx.on_close(clock.close)
    ctx.declare_topic("events", TaskEvent)
    ctx.declare_topic("viz/log", fg.Log)

    def publish(event: TaskEvent) -> None:
        now = clock.now_ns()
        ctx.publish("events", event, now)
        ctx.publish("viz/log", event_log(event, now), now)

    scheduler = Scheduler(ctx.client, publish, TaskStore(ctx.data_dir / "tasks", KEPT_TASKS))
    ctx.health_extra = scheduler.health  # srs status shows its task
    ctx.on_stop(scheduler.close)  # before its token goes: the running task left for the next coordinator
    ctx.server.add("start", StartRequest, StartReply, scheduler.start, max_bytes=MAX_REQUEST_BYTES)  # an inline scenario
    ctx.server.add("status", TaskRequest, TaskStatus, scheduler.status, idempotent=True)
    ctx.server.add("queue", QueueRequest, QueueReply, scheduler.queued, idempotent=True)
    ctx.server.add("pause", TaskRequest, TaskStatus, scheduler.pause, idempotent=True)
    ctx.server.add("resume", TaskRequest, TaskStatus, scheduler.resume, idempotent=True)
    ctx.server.add("cancel", TaskRequest, TaskStatus, scheduler.cancel, idempotent=True)
    scheduler.take_up()
