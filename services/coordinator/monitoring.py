"""The monitoring layer: one task's interventions from above — pause, resume and pre-emption (a cancel or a
higher-priority request) — checked before every call the task makes."""

from __future__ import annotations

import threading

from services.coordinator.statemachine import CancelToken, Context

PAUSE_POLL_S = 0.1


class Monitor:
    """Holds a task's cancel token and pause switch; states pass its gate before acting."""

    def __init__(self) -> None:
        self.token = CancelToken()
        self.reason = ""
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
        if not self.token.preempt_requested:
            self.reason = reason
        self.token.preempt()
        self._running.set()

    def gate(self, ctx: Context) -> bool:
        """Wait while paused; False if the state was preempted (before or while waiting)."""
        while not self._running.is_set():
            if ctx.wait(PAUSE_POLL_S):
                return False
        return not ctx.preempt_requested
