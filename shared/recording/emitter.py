"""Hands exchange records to the recorder without ever blocking the caller.

`emit` appends to a bounded queue; a background thread publishes with congestion control DROP.
A full queue drops the record and counts it; the recorder sees the gap in `seq` as well.
"""

from __future__ import annotations

import queue
import threading

import msgspec
import zenoh

from shared.messages.record import Exchange
from shared.keys import record_key


class ExchangeEmitter:
    """Per-process sender of Exchange records to srs-rec/v1/<process>."""

    def __init__(self, session: zenoh.Session, process: str, capacity: int = 10_000) -> None:
        self.process = process
        self.dropped = 0
        self.sent = 0
        self._seq = 0
        self._lock = threading.Lock()
        self._queue: queue.Queue[Exchange | None] = queue.Queue(capacity)
        self._publisher = session.declare_publisher(
            record_key(process), congestion_control=zenoh.CongestionControl.DROP, encoding=zenoh.Encoding.APPLICATION_JSON
        )
        self._encode = msgspec.json.Encoder().encode
        self._thread = threading.Thread(target=self._run, name=f"{process}-rec-emitter", daemon=True)
        self._thread.start()

    def emit(self, record: Exchange) -> None:
        """Queue a record for the recorder; drop (and count) it if the queue is full."""
        with self._lock:
            self._seq += 1
            record = msgspec.structs.replace(record, process=self.process, seq=self._seq)
        try:
            self._queue.put_nowait(record)
        except queue.Full:
            with self._lock:
                self.dropped += 1

    def _run(self) -> None:
        while (record := self._queue.get()) is not None:
            try:
                self._publisher.put(self._encode(record))
                self.sent += 1
            except zenoh.ZError:
                with self._lock:
                    self.dropped += 1

    def close(self, timeout: float = 2.0) -> None:
        """Send what is queued (up to `timeout`), then stop."""
        try:
            self._queue.put(None, timeout=timeout)
        except queue.Full:
            pass
        self._thread.join(timeout)
        self._publisher.undeclare()
