"""The execution context handed to every state: its path, its cancel token and the event sink."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterable, Iterator

from .introspection import Event, EventSink
from .preemption import CancelToken


class Context:
    """What a running state may ask of its runner: preemption, cancellable waits, introspection."""

    def __init__(self, token: CancelToken, path: str, sink: EventSink) -> None:
        """Bind a state's position in the tree to its own cancel token and the shared sink."""
        self.token = token
        self.path = path
        self._sink = sink

    @property
    def preempt_requested(self) -> bool:
        """Whether this state has been asked to stop."""
        return self.token.preempt_requested

    @property
    def abandoned(self) -> bool:
        """Whether the runner stopped waiting for this state."""
        return self.token.abandoned

    def wait(self, seconds: float) -> bool:
        """Sleep up to `seconds`, returning early (True) if preempted."""
        return self.token.wait(seconds)

    @contextlib.contextmanager
    def on_preempt(self, cancel: Callable[[], None]) -> Iterator[None]:
        """Within the block, call `cancel` (e.g. cancel an in-flight RPC) if this state is preempted."""
        unregister = self.token.on_preempt(cancel)
        try:
            yield
        finally:
            unregister()

    def preempt(self) -> None:
        """Ask this state and everything running below it to stop."""
        self.token.preempt()

    def abandon(self) -> None:
        """Preempt this state and stop listening to it: its later events and userdata writes are refused."""
        self.token.abandon()

    def child(self, label: str) -> Context:
        """Context for child `label`: path one level down, a token its parent can preempt."""
        return Context(self.token.child(), f"{self.path}/{label}", self._sink)

    def isolated(self) -> Context:
        """Same path with its own child token, so a runner can abandon the state without abandoning itself."""
        return Context(self.token.child(), self.path, self._sink)

    def emit(self, kind: str, keys: Iterable[str], outcome: str | None = None, error: str | None = None) -> None:
        """Publish an introspection event for this state unless it was abandoned."""
        if self.abandoned:
            return
        self._sink.emit(Event(kind, self.path, time.time(), tuple(sorted(keys)), outcome, error))
