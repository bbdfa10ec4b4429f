"""The coordinator as a service "coordinator": start a fetch task (returns its id), status, pause, resume and
cancel; every task's events are published on srs/v1/coordinator/events."""

from __future__ import annotations

from services.coordinator.scheduler import Scheduler
from shared.messages.coordinator import (
    StartReply,
    StartRequest,
    TaskRequest,
    TaskStatus,
)
from shared.service import ServiceContext


def build(ctx: ServiceContext) -> None:
    """Create the scheduler and register its methods."""
    scheduler = Scheduler(ctx.client, lambda event: ctx.publish("events", event))
    ctx.on_close(scheduler.close)
    ctx.server.add("start", StartRequest, StartReply, scheduler.start)
    ctx.server.add("status", TaskRequest, TaskStatus, scheduler.status, idempotent=True)
    ctx.server.add("pause", TaskRequest, TaskStatus, scheduler.pause, idempotent=True)
    ctx.server.add("resume", TaskRequest, TaskStatus, scheduler.resume, idempotent=True)
    ctx.server.add("cancel", TaskRequest, TaskStatus, scheduler.cancel, idempotent=True)
