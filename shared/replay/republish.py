"""`srs replay FILE`: re-publish recorded messages at their original pace, or `rate` times faster."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

import zenoh

from shared.replay.log_reader import Recorded

REPLAY_PREFIX = "srs-replay"


def republish(session: zenoh.Session, messages: Iterable[Recorded], rate: float, prefix: str = REPLAY_PREFIX,
              on_message: Callable[[Recorded], None] = lambda m: None) -> int:
    """Put each message on <prefix>/<topic> keeping the recorded spacing divided by `rate` (0: as fast as possible)."""
    publishers: dict[str, zenoh.Publisher] = {}
    t0_log: int | None = None
    t0_wall = time.monotonic()
    count = 0
    try:
        for m in messages:
            if t0_log is None:
                t0_log = m.log_time
            if rate > 0:
                due = t0_wall + (m.log_time - t0_log) / 1e9 / rate
                if (wait := due - time.monotonic()) > 0:
                    time.sleep(wait)
            key = f"{prefix}/{m.topic}" if prefix else m.topic
            pub = publishers.get(key)
            if pub is None:
                pub = publishers[key] = session.declare_publisher(key, encoding=zenoh.Encoding.APPLICATION_JSON)
            pub.put(m.data)
            count += 1
            on_message(m)
    finally:
        for pub in publishers.values():
            pub.undeclare()
    return count
