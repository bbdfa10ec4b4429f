"""The coordinator's tasks by id: one runs at a time (there is one robot); a start with a higher priority
preempts the running task, an equal or lower one is refused. With a task store, every task is on disk: a
restarted coordinator answers for the tasks of the one before and takes up the task that was running."""

from __future__ import annotations

import logging
import threading
import uuid
from collections.abc import Callable

import msgspec

from services.coordinator.task import Task
from services.coordinator.task_store import TaskRecord, TaskStore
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
log = logging.getLogger(__name__)


class EndedTask:
    """A task an earlier coordinator ran to its end: its saved status, for status queries."""

    running = False

    def __init__(self, status: TaskStatus) -> None:
        self._status = status

    def status(self) -> TaskStatus:
        """The task as it ended."""
        return self._status

    def cancel(self, reason: str, wait_s: float) -> None:
        """Nothing to stop."""

    def pause(self) -> None:
        """Nothing to hold."""

    def resume(self) -> None:
        """Nothing to let go on."""


class Scheduler:
    """Starts, finds and controls tasks; keeps the last KEPT_TASKS for status queries (and on disk in `store`)."""

    def __init__(self, client: Client, publish: Callable[[TaskEvent], None], store: TaskStore | None = None) -> None:
        self.client = client
        self.publish = publish
        self.store = store
        self.tasks: dict[str, Task | EndedTask] = {}
        self.current: Task | None = None
        self._lock = threading.Lock()

    def take_up(self) -> None:
        """Load the tasks an earlier coordinator left in the store: the ended ones for status queries, the latest
        unfinished one taken up again (an older unfinished one is reported interrupted)."""
        if self.store is None:
            return
        records = self.store.load()
        unfinished = [r for r in records if r.status.result is None]
        for record in records:
            if record.status.result is not None:
                self.tasks[record.status.task_id] = EndedTask(record.status)
        for record in unfinished:
            task = self._restored(record)
            if task is None:
                continue
            self._keep(task)
            if record is unfinished[-1]:
                log.info("taking up task %s after step %d", task.id, len(record.status.steps))
                task.start()
            else:
                task.abandon("the coordinator restarted while a later task was running")

    def _restored(self, record: TaskRecord) -> Task | None:
        """The task of a saved record, or None (kept as interrupted) if it can no longer be run."""
        try:
            return Task(record.status.task_id, record.request, self.client, self.publish, self.store, record)
        except ValueError as exc:
            log.warning("task %s cannot be taken up: %s", record.status.task_id, exc)
            self.tasks[record.status.task_id] = EndedTask(msgspec.structs.replace(record.status, state="interrupted"))
            return None

    def start(self, req: StartRequest) -> StartReply:
        """Start a task, preempting the running one if the new priority is higher."""
        with self._lock:
            running = self.current if self.current is not None and self.current.running else None
            if running is not None and req.priority <= running.request.priority:
                raise RpcError("unavailable", f"task {running.id} (priority {running.request.priority}) is running; "
                                              f"a start needs a higher priority to preempt it")
            try:
                task = Task(uuid.uuid4().hex[:12], req, self.client, self.publish, self.store)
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
        for old in [i for i, t in self.tasks.items() if not t.running][: max(0, len(self.tasks) - KEPT_TASKS)]:
            del self.tasks[old]
        if self.store is not None:
            self.store.prune()

    def task(self, req: TaskRequest) -> Task | EndedTask:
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
