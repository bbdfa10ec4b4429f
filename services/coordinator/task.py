"""One fetch task on its own worker thread: its monitor (pause, resume, pre-emption), its journal, and the
machine the configuration layer builds for it."""

from __future__ import annotations

import threading
from collections.abc import Callable

from services.coordinator.calls import Link
from services.coordinator.configuration import check_request, task_machine
from services.coordinator.journal import Journal
from services.coordinator.monitoring import Monitor
from services.coordinator.outcomes import COUNTERS, SUCCEEDED
from services.coordinator.statemachine import PREEMPTED, run
from shared.messages.coordinator import Outcome, StartRequest, TaskEvent, TaskStatus
from shared.rpc import Client

OUTCOMES: dict[str, Outcome] = {SUCCEEDED: "succeeded", PREEMPTED: "preempted"}


class Task:
    """A task ready to run; ValueError at construction if its request cannot be run."""

    def __init__(self, task_id: str, req: StartRequest, client: Client, publish: Callable[[TaskEvent], None]) -> None:
        self.id = task_id
        self.request = req
        self.scenario = check_request(req)
        self.monitor = Monitor()
        self.journal = Journal(task_id, req.obj, req.priority, publish)
        self.machine = task_machine(req, self.scenario, Link(client, self.monitor, self.journal))
        self.machine.validate("TASK")
        self._thread = threading.Thread(target=self._run, name=f"task-{task_id}", daemon=True)

    @property
    def running(self) -> bool:
        """Whether the task has not ended yet."""
        return self.journal.result is None

    def start(self) -> None:
        """Run the task on its worker thread."""
        self._thread.start()

    def _run(self) -> None:
        """Run the machine under the monitor's token (its counters at 0 in the root userdata), then close the journal
        with the outcome and the counts."""
        counts = dict.fromkeys(COUNTERS, 0)
        ended = run(self.machine, counts, token=self.monitor.token, listeners=[self.journal.on_event], label="TASK")
        outcome = OUTCOMES.get(ended, "failed")
        self.journal.finish(outcome, self.scenario.name if self.scenario else "",
                            self.monitor.reason if outcome == "preempted" else "", counts)

    def pause(self) -> None:
        """Hold the task before its next call."""
        if self.running and not self.monitor.paused:
            self.monitor.pause()
            self.journal.set_state("paused")

    def resume(self) -> None:
        """Let a paused task go on."""
        if self.running and self.monitor.paused:
            self.monitor.resume()
            self.journal.set_state("running")

    def cancel(self, reason: str, wait_s: float) -> None:
        """Preempt the task and wait up to `wait_s` for it to end."""
        self.monitor.preempt(reason)
        self._thread.join(wait_s)

    def status(self) -> TaskStatus:
        """The task as it is now."""
        return self.journal.status()
