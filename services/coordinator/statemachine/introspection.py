"""Introspection events (state entered, outcome) delivered to listener callbacks."""

from __future__ import annotations

import dataclasses
import logging
import threading
from collections.abc import Callable, Iterable
from typing import Any

log = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True)
class Event:
    """One step of an execution: `kind` is "enter" or "outcome", `path` like "FETCH/MOVE"."""

    kind: str
    path: str
    t: float
    userdata_keys: tuple[str, ...] = ()
    outcome: str | None = None
    error: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """The event as a plain dict, ready to serialise and publish."""
        return dataclasses.asdict(self)


Listener = Callable[[Event], None]


class EventSink:
    """Delivers events to listeners one at a time, so listeners need no locking of their own."""

    def __init__(self, listeners: Iterable[Listener] = ()) -> None:
        """Keep the listeners that will receive every event."""
        self._listeners = tuple(listeners)
        self._lock = threading.Lock()

    def emit(self, event: Event) -> None:
        """Give `event` to each listener; a failing listener is logged and never stops execution."""
        with self._lock:
            for listener in self._listeners:
                try:
                    listener(event)
                except Exception:
                    log.exception("introspection listener %r failed", listener)
