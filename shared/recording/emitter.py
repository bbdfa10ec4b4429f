"""Hands exchange records to the recorder without ever blocking the caller.

`emit` is an append to a bounded deque (no lock, no wake-up); a background thread drains it every few
milliseconds, stamps each record with the process name and a sequence number, and publishes it with
congestion control BLOCK (only this thread waits, never the caller). While no recorder subscribes
(it is restarting), records wait in the deque and go out when one is back. A full deque drops the
record and counts it; the recorder sees the gap in `seq` as well, so what is lost anywhere on the
way is counted; so is what is still waiting when the process closes.
"""

from __future__ import annotations

import collections
import threading

import msgspec
import zenoh

from shared.keys import record_key
from shared.messages.record import Exchange

DRAIN_PERIOD_S = 0.005


class ExchangeEmitter:
    """Per-process sender of Exchange records to srs-rec/v1/<process>."""

    def __init__(self, session: zenoh.Session, process: str, capacity: int = 10_000) -> None:
        self.process = process
        self.capacity = capacity
        self.dropped = 0
        self.sent = 0
        self._seq = 0
        self._pending: collections.deque[Exchange] = collections.deque()
        self._publisher = session.declare_publisher(
            record_key(process), congestion_control=zenoh.CongestionControl.BLOCK, encoding=zenoh.Encoding.APPLICATION_JSON
        )
        self._encode = msgspec.json.Encoder().encode
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"{process}-rec-emitter", daemon=True)
        self._thread.start()

    @property
    def waiting(self) -> int:
        """Records queued and not yet sent (waiting for a recorder, or for the next drain)."""
        return len(self._pending)

    def emit(self, record: Exchange) -> None:
        """Queue a record for the recorder; drop (and count) it if the queue is full."""
        if len(self._pending) >= self.capacity:
            self._seq += 1  # the number is spent, so the recorder sees the hole too
            self.dropped += 1
            return
        self._pending.append(record)

    def _drain(self) -> None:
        while self._pending and self._publisher.matching_status.matching:  # type: ignore[attr-defined]  # the stub says bool; it is a MatchingStatus
            record = self._pending.popleft()
            self._seq += 1
            try:
                self._publisher.put(self._encode(msgspec.structs.replace(record, process=self.process, seq=self._seq)))
                self.sent += 1
            except zenoh.ZError:
                self.dropped += 1

    def _run(self) -> None:
        while not self._stop.wait(DRAIN_PERIOD_S):
            self._drain()
        self._drain()

    def close(self, timeout: float = 2.0) -> None:
        """Send what is queued (up to `timeout`), count what no recorder took as dropped, then stop."""
        self._stop.set()
        self._thread.join(timeout)
        self.dropped += len(self._pending)
        self._pending.clear()
        self._publisher.undeclare()
