"""Cancel tokens: a tree of sticky preempt flags with callbacks for in-flight calls."""

from __future__ import annotations

import logging
import threading
import weakref
from collections.abc import Callable

log = logging.getLogger(__name__)


class CancelToken:
    """A preempt request that is never lost: once set it stays set and reaches every child token."""

    def __init__(self, parent: CancelToken | None = None) -> None:
        """Create a token; a child of a preempted parent starts preempted."""
        self._parent = parent
        self._event = threading.Event()
        self._lock = threading.Lock()
        self._callbacks: list[Callable[[], None]] = []
        self._children: weakref.WeakSet[CancelToken] = weakref.WeakSet()
        self._abandoned = False

    @property
    def preempt_requested(self) -> bool:
        """Whether preemption was requested on this token or an ancestor."""
        return self._event.is_set()

    @property
    def abandoned(self) -> bool:
        """Whether a runner gave up waiting on this token's work (or an ancestor's)."""
        return self._abandoned or (self._parent is not None and self._parent.abandoned)

    def child(self) -> CancelToken:
        """Make a token preempted whenever this one is, but preemptible on its own."""
        token = CancelToken(self)
        with self._lock:
            if self._event.is_set():
                token._event.set()
            else:
                self._children.add(token)
        return token

    def wait(self, seconds: float) -> bool:
        """Sleep up to `seconds`, waking early on preempt; True if preempted."""
        return self._event.wait(seconds)

    def on_preempt(self, callback: Callable[[], None]) -> Callable[[], None]:
        """Run `callback` on preempt (now, if already preempted); return a function that unregisters it."""
        with self._lock:
            pending = not self._event.is_set()
            if pending:
                self._callbacks.append(callback)
        if not pending:
            _call(callback)
        return lambda: self._unregister(callback)

    def preempt(self) -> None:
        """Request preemption here and below, running every registered cancel callback once."""
        with self._lock:
            if self._event.is_set():
                return
            self._event.set()
            callbacks, self._callbacks = self._callbacks, []
            children = list(self._children)
        for callback in callbacks:
            _call(callback)
        for token in children:
            token.preempt()

    def abandon(self) -> None:
        """Preempt and mark the work as abandoned, so late writes and events from it are refused."""
        self._abandoned = True
        self.preempt()

    def _unregister(self, callback: Callable[[], None]) -> None:
        """Forget a callback whose in-flight call has finished."""
        with self._lock:
            if callback in self._callbacks:
                self._callbacks.remove(callback)


def _call(callback: Callable[[], None]) -> None:
    """Run a cancel callback; a failing one is logged so the others still run."""
    try:
        callback()
    except Exception:
        log.exception("cancel callback %r failed", callback)
