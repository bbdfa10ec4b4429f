"""One fetch task on its own worker thread: its monitor (pause, resume, pre-emption), its journal (kept on disk
when the coordinator has a task store), and the machine the configuration layer builds for it.

A task goes on after a restart under it, from what the KB knows (the fetch plans again, so it re-localises,
re-grounds and re-detects before acting): after the simulator restarted, if the world it finds still holds what
the task did there; after the coordinator restarted (a task taken up from the store), the same, and the task is
reported `interrupted` with its last step when it cannot go on. A coordinator that stops cleanly (SIGTERM) does
as well as one that crashed: it suspends the running task (the base stopped, the task saved `interrupted` with its
last step) for the next coordinator to take up."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable

from services.coordinator.calls import Link
from services.coordinator.configuration import check_request, crowd_patience_s, task_machine
from services.coordinator.journal import Journal
from services.coordinator.monitoring import Monitor
from services.coordinator.outcomes import COUNTERS, SUCCEEDED
from services.coordinator.statemachine import PREEMPTED, StateMachine, run
from services.coordinator.task_store import TaskRecord, TaskStore
from services.coordinator.world_watch import SimWatch
from shared.messages import kb
from shared.messages.coordinator import Outcome, StartRequest, TaskEvent, TaskStatus
from shared.rpc import Client, RpcError

OUTCOMES: dict[str, Outcome] = {SUCCEEDED: "succeeded", PREEMPTED: "preempted"}
MAX_RESUMES = 3
"""How often one task goes on after a restart under it; past that it ends (a restart loop is not progress)."""
KB_TIMEOUT_S = 10.0


class Task:
    """A task ready to run; ValueError at construction if its request cannot be run. With `restored`, the task
    an earlier coordinator saved in `store`, taken up again."""

    def __init__(self, task_id: str, req: StartRequest, client: Client, publish: Callable[[TaskEvent], None],
                 store: TaskStore | None = None, restored: TaskRecord | None = None) -> None:
        self.id = task_id
        self.request = req
        self.scenario = check_request(req)
        self.monitor = Monitor()
        self.journal = Journal(task_id, req.obj, req.priority, publish)
        self.counts = dict.fromkeys(COUNTERS, 0)
        self.store = store
        fresh = True
        if restored is not None:
            self.journal.restore(restored.status, restored.findings, restored.seq)
            self.counts.update(restored.counts)
            fresh = not any(s.path.startswith("TASK/FETCH") for s in restored.status.steps)  # still setting up: do it again
        self.world = SimWatch(client, "" if fresh else restored.sim_boot if restored is not None else "")
        self.link = Link(client, self.monitor, self.journal, self.world, crowd_patience_s(req))
        self.resumed = restored is not None
        self.leaving = False
        """Whether this coordinator is stopping and leaves the task to the next (saved as `left`)."""
        self.taken_up_after = ""
        """Why an earlier coordinator left the task: it stopped (and said so on disk) or it restarted (a crash)."""
        if restored is not None:
            self.taken_up_after = "the coordinator stopped" if restored.left else "the coordinator restarted"
            if not restored.left:  # a crash left no word: say it now
                self.journal.interruption = f"{self.taken_up_after} {self.journal.where()}"
        self.machine = self._machine(fresh)
        if restored is not None and restored.status.state == "paused":
            self.monitor.pause()
            self.journal.state = "paused"
        if store is not None:
            self.journal.persist = self._save
        self.on_end: Callable[[Task], None] = lambda task: None
        """Called on the task's thread once it has ended (the scheduler starts the next queued task there)."""
        self._thread = threading.Thread(target=self._run, name=f"task-{task_id}", daemon=True)

    def _machine(self, with_setup: bool) -> StateMachine:
        """The task's machine: set the world up (if it has a scenario and `with_setup`) and fetch; validated."""
        machine = task_machine(self.request, self.scenario if with_setup else None, self.link)
        machine.validate("TASK")
        return machine

    def _save(self) -> None:
        """Write the task to the store as it is now."""
        assert self.store is not None
        self.store.save(TaskRecord(request=self.request, status=self.journal.status(), findings=self.journal.findings,
                                   counts=dict(self.counts), resumes=self.journal.resumes, sim_boot=self.world.boot,
                                   seq=self.journal.seq, left=self.leaving))

    @property
    def running(self) -> bool:
        """Whether the task has not ended yet."""
        return self.journal.result is None

    def start(self) -> None:
        """Save the task (it exists from now on, whatever happens to the coordinator) and run it on its thread."""
        if self.journal.state in ("queued", "interrupted"):
            self.journal.set_state("running")  # saved as it is told
        elif self.store is not None:
            self._save()
        self._thread.start()

    def queue(self) -> None:
        """Save the task as waiting for the robot (a restarted coordinator queues it again) and tell listeners."""
        self.journal.set_state("queued")

    def withdraw(self, reason: str) -> None:
        """End a queued task that never ran: preempted, for `reason`."""
        self.journal.finish("preempted", self.scenario.name if self.scenario else "", reason, self.counts)

    def _run(self) -> None:
        """Run the machine under the monitor's token (its counters in the root userdata), again from the KB's belief
        after each restart under it that left its work in place; then close the journal with the outcome."""
        machine: StateMachine | None = self.machine
        why, gave_up_as = "", "failed"
        if self.resumed:
            (machine, why), gave_up_as = self._go_on(self.taken_up_after), "interrupted"
        ended = PREEMPTED
        while machine is not None:
            ended = run(machine, self.counts, token=self.monitor.token, listeners=[self.journal.on_event], label="TASK")
            cause = self.monitor.interrupted
            if ended != PREEMPTED or not cause or not self.monitor.rearm():
                break
            (machine, why), gave_up_as = self._go_on(cause), "failed"
        if self.leaving and ended == PREEMPTED and not why and not self.monitor.cancelled:
            return  # the coordinator stops: the task stays on disk, interrupted, for the next one (one ending now ends)
        outcome: Outcome = gave_up_as if why else OUTCOMES.get(ended, "failed")  # type: ignore[assignment]
        if why:
            self.journal.fail(why)
        if self.link.reservations is not None:  # before the result is out: a finished task holds nothing
            self.link.reservations.release()
        self.journal.finish(outcome, self.scenario.name if self.scenario else "",
                            self.monitor.reason if outcome == "preempted" else "", self.counts)
        self.on_end(self)

    def abandon(self, why: str) -> None:
        """End a task taken up from the store without running it: interrupted, with its last step."""
        self.journal.fail(f"{why}; stopped {self.journal.where()}")
        self.journal.finish("interrupted", self.scenario.name if self.scenario else "", "", self.counts)

    def _go_on(self, cause: str) -> tuple[StateMachine | None, str]:
        """After a restart (`cause`): the machine to take the task up with, or None and why it cannot go on."""
        if self.journal.resumes >= MAX_RESUMES:
            return None, f"{cause}; stopped {self.journal.where()}: {self.journal.resumes} restarts under this task already"
        self.journal.resumes += 1
        if not self.world.boot:  # nothing done in the simulator yet: start from the top
            return self._machine(True), ""
        if lost := self.world.world_lost(self.request.obj, self.journal.status().steps):
            return None, f"{cause} and the simulator's world was lost: {lost}; stopped {self.journal.where()}"
        self._tell_kb_what_the_sim_holds()
        return self._machine(False), ""

    def _tell_kb_what_the_sim_holds(self) -> None:
        """Tell the KB what the simulator holds of the task's object: a grasp (or a put on the tray) whose reply, or
        whose telling of the KB, was lost with the coordinator still happened, so the plan goes on from there
        rather than grasping again (a KB change sets a state: telling it twice is telling it once)."""
        try:
            state = self.world.state()
        except RpcError:
            return
        obj = self.request.obj
        change: kb.Change | None = kb.Grasped(obj) if state.holding == obj else kb.OnTray(obj) if obj in state.tray else None
        if change is not None:
            with contextlib.suppress(RpcError):
                self.link.client.call("kb", "update", kb.UpdateRequest(change, self.link.robot), kb.UpdateReply, KB_TIMEOUT_S)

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
        if self._thread.is_alive():
            self._thread.join(wait_s)

    def suspend(self, why: str, wait_s: float) -> None:
        """The coordinator is stopping: save the task as interrupted here (paused stays paused) before anything
        else can go wrong, then end its run (its drive stopped) and wait up to `wait_s` for that."""
        self.leaving = True
        self.journal.interrupt(why, None if self.monitor.paused else "interrupted")
        self.monitor.suspend()
        if self._thread.is_alive():
            self._thread.join(wait_s)

    def status(self) -> TaskStatus:
        """The task as it is now."""
        return self.journal.status()
