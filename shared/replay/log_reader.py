"""Reading a recorded log back: messages in time order, filtered by topic pattern and time range."""

from __future__ import annotations

import fnmatch
import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.reader import make_reader

from shared.recording.logcheck import check_log, reading


@dataclass(frozen=True)
class Recorded:
    """One recorded message: its channel topic, schema name, log time and raw JSON."""

    topic: str
    schema: str
    log_time: int
    data: bytes

    @property
    def is_exchange(self) -> bool:
        return self.schema.startswith("srs.Exchange.")

    def exchange(self) -> dict[str, Any]:
        """The Exchange record as plain JSON data (only for exchange channels)."""
        return json.loads(self.data)


def read(path: Path, topics: tuple[str, ...] = (), start_s: float | None = None, end_s: float | None = None) -> Iterator[Recorded]:
    """Messages of `path` in log-time order; `topics` are glob patterns; times are seconds from the first message.
    BadLog if `path` is not a complete MCAP log."""
    check_log(path)
    with reading(path), open(path, "rb") as f:
        reader = make_reader(f)
        first: int | None = None
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            first = message.log_time if first is None else first
            t = (message.log_time - first) / 1e9
            if start_s is not None and t < start_s:
                continue
            if end_s is not None and t > end_s:
                break
            if topics and not any(fnmatch.fnmatchcase(channel.topic, p) for p in topics):
                continue
            yield Recorded(channel.topic, schema.name if schema else "", message.log_time, message.data)


def canonical(payload: Any) -> str:
    """A request's identity for matching: its JSON with sorted keys."""
    return json.dumps(payload, sort_keys=True, separators=(",", ":"))
