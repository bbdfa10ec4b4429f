"""The coordinator's tasks by id: one runs at a time (there is one robot); a start with a higher priority
preempts the running task, an equal or lower one is refused."""

from __future__ import annotations

import threading
import uuid
from collections.abc import Callable

from services.coordinator.task import Task
from shared.messages.coordinator import (
    StartReply,
    StartRequest,
    TaskEvent,
    TaskRequest,
    TaskStatus,
)
from shared.rpc import Client, RpcError

STOP_WAIT_S = 2.0
KEPT_TASKS = 100


class Scheduler:
    """Starts, finds and controls tasks; keeps the last KEPT_TASKS for status queries."""

    def __init__(self, client: Client, publish: Callable[[TaskEvent], None]) -> None:
        self.client = client
        self.publish = publish
        self.tasks: dict[str, Task] = {}
        self.current: Task | None = None
        self._lock = threading.Lock()

    def start(self, req: StartRequest) -> StartReply:
        """Start a task, preempting the running one if the new priority is higher."""
        with self._lock:
            running = self.current if self.current is not None and self.current.running else None
            if running is not None and req.priority <= running.request.priority:
                raise RpcError("unavailable", f"task {running.id} (priority {running.request.priority}) is running; "
                                              f"a start needs a higher priority to preempt it")
            try:
                task = Task(uuid.uuid4().hex[:12], req, self.client, self.publish)
            except ValueError as exc:
                raise RpcError("bad_request", str(exc)) from exc
            if running is not None:
                running.cancel(f"preempted by task {task.id} of priority {req.priority}", STOP_WAIT_S)
            self._keep(task)
            task.start()
        return StartReply(task.id, running.id if running is not None else "")

    def _keep(self, task: Task) -> None:
        """Make `task` the current one, forgetting the oldest ended tasks beyond KEPT_TASKS."""
        self.tasks[task.id] = self.current = task
        for old in [t for t in self.tasks.values() if not t.running][: max(0, len(self.tasks) - KEPT_TASKS)]:
            del self.tasks[old.id]

    def task(self, req: TaskRequest) -> Task:
        """The task named by the request; not_found otherwise."""
        task = self.tasks.get(req.task_id)
        if task is None:
            raise RpcError("not_found", f"no task {req.task_id!r}")
        return task

    def status(self, req: TaskRequest) -> TaskStatus:
        """The task as it is now."""
        return self.task(req).status()

    def cancel(self, req: TaskRequest) -> TaskStatus:
        """Preempt the task; the reply comes once it has ended (or after STOP_WAIT_S)."""
        task = self.task(req)
        task.cancel("cancelled", STOP_WAIT_S)
        return task.status()

    def pause(self, req: TaskRequest) -> TaskStatus:
        """Hold the task before its next call."""
        task = self.task(req)
        task.pause()
        return task.status()

    def resume(self, req: TaskRequest) -> TaskStatus:
        """Let a paused task go on."""
        task = self.task(req)
        task.resume()
        return task.status()

    def close(self) -> None:
        """Preempt every running task (the service is stopping)."""
        for task in list(self.tasks.values()):
            if task.running:
                task.cancel("the coordinator stopped", STOP_WAIT_S)
