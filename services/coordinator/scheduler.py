"""The coordinator's tasks by id: one runs at a time (there is one robot); a start with a higher priority
preempts the running task, an equal or lower one waits in the robot's queue and starts when the tasks before it
have ended. With a task store, every task is on disk: a restarted coordinator answers for the tasks of the one
before, takes up the task that was running and keeps the queue as it was."""

from __future__ import annotations

import logging
import threading
import uuid
from collections.abc import Callable

import msgspec

from services.coordinator.task import Task
from services.coordinator.task_store import TaskRecord, TaskStore
from shared.messages.coordinator import (
    QueuedTask,
    QueueReply,
    QueueRequest,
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
    """Starts, queues, finds and controls tasks; keeps the last KEPT_TASKS for status queries (and on disk in
    `store`, queued ones too)."""

    def __init__(self, client: Client, publish: Callable[[TaskEvent], None], store: TaskStore | None = None) -> None:
        self.client = client
        self.publish = publish
        self.store = store
        self.tasks: dict[str, Task | EndedTask] = {}
        self.current: Task | None = None
        self.queue: list[Task] = []
        """The tasks waiting for the robot, in the order they will run."""
        self._closing = False
        self._lock = threading.Lock()

    def take_up(self) -> None:
        """Load the tasks an earlier coordinator left in the store: the ended ones for status queries, the queued
        ones queued again in their order, the latest running one taken up again (an older running one is reported
        interrupted); with none running, the first queued one starts."""
        if self.store is None:
            return
        records = self.store.load()
        unfinished = [r for r in records if r.status.result is None and r.status.state != "queued"]
        for record in records:
            if record.status.result is not None:
                self.tasks[record.status.task_id] = EndedTask(record.status)
        with self._lock:
            for record in sorted((r for r in records if r.status.state == "queued" and r.status.result is None),
                                 key=lambda r: -r.request.priority):  # oldest first within a priority (load's order)
                self._queue_again(record)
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
            if self._running() is None:
                self._start_next()

    def _restored(self, record: TaskRecord) -> Task | None:
        """The task of a saved record, or None (kept as interrupted) if it can no longer be run."""
        try:
            return self._new(record.status.task_id, record.request, record)
        except ValueError as exc:
            log.warning("task %s cannot be taken up: %s", record.status.task_id, exc)
            self.tasks[record.status.task_id] = EndedTask(msgspec.structs.replace(record.status, state="interrupted"))
            return None

    def _queue_again(self, record: TaskRecord) -> None:
        """Put a task saved as queued back at the end of the queue, as it was (its events number on)."""
        try:
            task = self._new(record.status.task_id, record.request)
        except ValueError as exc:
            log.warning("queued task %s cannot be run: %s", record.status.task_id, exc)
            self.tasks[record.status.task_id] = EndedTask(msgspec.structs.replace(record.status, state="interrupted"))
            return
        task.journal.restore(record.status, record.findings, record.seq)
        task.journal.state = "queued"
        self.tasks[task.id] = task
        self.queue.append(task)

    def _new(self, task_id: str, req: StartRequest, restored: TaskRecord | None = None) -> Task:
        """A task that starts the next queued one when it ends; ValueError if its request cannot be run."""
        task = Task(task_id, req, self.client, self.publish, self.store, restored)
        task.on_end = self._ended
        task.link.idle = lambda: not self.queue  # read, not changed: a task queued a moment later waits for the park
        return task

    def _running(self) -> Task | None:
        """The task the robot is busy with (running or paused), if any."""
        return self.current if self.current is not None and self.current.running else None

    def start(self, req: StartRequest) -> StartReply:
        """Start a task, preempting the running one if the new priority is higher; queue it behind the tasks of
        an equal or higher priority otherwise."""
        try:
            task = self._new(uuid.uuid4().hex[:12], req)
        except ValueError as exc:
            raise RpcError("bad_request", str(exc)) from exc
        with self._lock:
            running = self._running()
            if running is None or req.priority <= running.request.priority:
                self._enqueue(task)
                if running is None:
                    self._start_next()
                return StartReply(task.id, queue_position=self._position(task))
            self._keep(task)  # current before the cancel: the preempted task's end starts nothing
        running.cancel(f"preempted by task {task.id} of priority {req.priority}", STOP_WAIT_S)
        with self._lock:
            if self.current is task and not self._closing:
                task.start()
        return StartReply(task.id, running.id)

    def _enqueue(self, task: Task) -> None:
        """Queue `task` after every queued task of its priority or higher, saved as queued; caller holds the lock."""
        at = next((i for i, t in enumerate(self.queue) if t.request.priority < task.request.priority), len(self.queue))
        self.queue.insert(at, task)
        self.tasks[task.id] = task
        task.queue()

    def _start_next(self) -> None:
        """Start the first queued task, if any; caller holds the lock."""
        if self.queue and not self._closing:
            task = self.queue.pop(0)
            self._keep(task)
            task.start()

    def _ended(self, task: Task) -> None:
        """A task ended (on its thread): the robot is free for the next queued one, unless another took over."""
        with self._lock:
            if self.current is task:
                self._start_next()

    def _position(self, task: Task | EndedTask) -> int:
        """The task's place in the queue (1: next), 0 if it is not queued."""
        return next((i + 1 for i, t in enumerate(self.queue) if t is task), 0)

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
        """The task as it is now (with its place in the queue while queued)."""
        task = self.task(req)
        with self._lock:
            position = self._position(task)
        status = task.status()
        return msgspec.structs.replace(status, queue_position=position) if position else status

    def queued(self, _: QueueRequest) -> QueueReply:
        """The running task and the queued ones, in the order the robot will do them."""
        with self._lock:
            tasks = ([running] if (running := self._running()) is not None else []) + self.queue
            return QueueReply([QueuedTask(t.id, t.journal.state, t.request, t.journal.interruption) for t in tasks])

    def cancel(self, req: TaskRequest) -> TaskStatus:
        """Preempt the task (a queued one leaves the queue); the reply comes once it has ended (or after STOP_WAIT_S)."""
        task = self.task(req)
        with self._lock:
            queued = task in self.queue and isinstance(task, Task)
            if queued:
                self.queue.remove(task)  # type: ignore[arg-type]
        if queued:
            task.withdraw("cancelled while queued")  # type: ignore[union-attr]
        else:
            task.cancel("cancelled", STOP_WAIT_S)
        return task.status()

    def pause(self, req: TaskRequest) -> TaskStatus:
        """Hold the task before its next call (a queued task has none yet: refused)."""
        task = self.task(req)
        with self._lock:
            if position := self._position(task):
                raise RpcError("bad_request", f"task {task.status().task_id} is queued (position {position}): it has "
                                              "nothing to pause yet; cancel it or let it start")
        task.pause()
        return task.status()

    def resume(self, req: TaskRequest) -> TaskStatus:
        """Let a paused task go on."""
        task = self.task(req)
        task.resume()
        return task.status()

    def health(self) -> dict[str, str]:
        """For `srs status`: the robot's latest task, and whether it was taken up after a stop or crash (or a
        simulator restart) under it, or ended interrupted."""
        if (task := self.current) is None:
            return {}
        s = task.status()
        line = f"{s.task_id} {s.state} ({s.obj})"
        if s.state == "interrupted" and s.result is not None:
            line += f": {s.result.reason}"
        elif s.interrupted:
            line += f", taken up after: {s.interrupted}"
        return {"task": line}

    def close(self) -> None:
        """The service is stopping: suspend the running task (saved interrupted with its last step, its drive
        stopped) for the next coordinator to take up, as after a crash; the queued ones stay queued on disk."""
        with self._lock:
            self._closing = True
            queued = list(self.queue)
        for task in list(self.tasks.values()):
            if isinstance(task, Task) and task.running and task not in queued:
                task.suspend("the coordinator stopped", STOP_WAIT_S)
