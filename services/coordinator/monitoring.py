"""The monitoring layer: one task's interventions from above — pause, resume and pre-emption (a cancel or a
higher-priority request) — checked before every call the task makes; and the task's own interruption, when the
world changed under it (the simulator restarted), which ends the run so that the task can go on afresh."""

from __future__ import annotations

import threading

from services.coordinator.statemachine import CancelToken, Context

PAUSE_POLL_S = 0.1


class Monitor:
    """Holds a task's cancel token and pause switch; states pass its gate before acting."""

    def __init__(self) -> None:
        self.token = CancelToken()
        self.reason = ""
        self.cancelled = False
        self.interrupted = ""
        """Why the run was stopped from within (to be taken up again), or ""."""
        self.suspended = False
        """Whether the coordinator is stopping: the run ends, the task is left to the next coordinator."""
        self._running = threading.Event()
        self._running.set()

    @property
    def paused(self) -> bool:
        """Whether the task is held at its next gate."""
        return not self._running.is_set()

    def pause(self) -> None:
        """Hold the task before its next call (the call in flight finishes)."""
        self._running.clear()

    def resume(self) -> None:
        """Let a paused task go on."""
        self._running.set()

    def preempt(self, reason: str) -> None:
        """Stop the task now: in-flight calls are abandoned and the machine ends "preempted"."""
        if not self.cancelled:
            self.reason = reason
        self.cancelled = True
        self.token.preempt()
        self._running.set()

    def interrupt(self, reason: str) -> None:
        """End the current run as preempted, to be taken up again (`rearm`) unless the user preempts meanwhile."""
        self.interrupted = reason
        self.token.preempt()

    def suspend(self) -> None:
        """End the run now (as a preemption does: in-flight calls abandoned, a drive stopped) without ending the
        task: the coordinator is stopping and its successor takes the task up."""
        self.suspended = True
        self.token.preempt()
        self._running.set()

    def rearm(self) -> bool:
        """A fresh token for the next run of an interrupted task; False if the user preempted it (or the
        coordinator is stopping) meanwhile."""
        if self.cancelled or self.suspended:
            return False
        self.token, self.interrupted = CancelToken(), ""
        return True

    def gate(self, ctx: Context) -> bool:
        """Wait while paused; False if the state was preempted (before or while waiting)."""
        while not self._running.is_set():
            if ctx.wait(PAUSE_POLL_S):
                return False
        return not ctx.preempt_requested
