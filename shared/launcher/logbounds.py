"""Service logs that stay small: each log line is cut to MAX_LINE characters (an input of megabytes is never
copied into the log), and a process's log file is rotated (copy, then truncate: the child keeps appending to
its open file) once it passes a size, keeping KEEP older files beside it (`kb.log.1` is the newest)."""

from __future__ import annotations

import logging
import os
import shutil
from pathlib import Path

MAX_LINE = 4000
MAX_LOG_BYTES = 10 * 1024 * 1024
KEEP = 3


class BoundedFormatter(logging.Formatter):
    """A formatter whose output (message, traceback included) is at most MAX_LINE characters."""

    def format(self, record: logging.LogRecord) -> str:
        text = super().format(record)
        if len(text) <= MAX_LINE:
            return text
        return f"{text[:MAX_LINE]}... ({len(text)} characters, cut)"


def bounded_logging(fmt: str) -> None:
    """Log INFO and up to stderr through a BoundedFormatter (what a service process does)."""
    handler = logging.StreamHandler()
    handler.setFormatter(BoundedFormatter(fmt))
    logging.basicConfig(level=logging.INFO, handlers=[handler])


def rotate_if_big(path: Path, max_bytes: int = MAX_LOG_BYTES, keep: int = KEEP) -> bool:
    """If `path` is over `max_bytes`: shift path.1.. path.<keep-1> up, copy path to path.1, truncate path."""
    try:
        if path.stat().st_size <= max_bytes:
            return False
    except FileNotFoundError:
        return False
    for n in range(keep - 1, 0, -1):
        older = path.with_name(f"{path.name}.{n}")
        if older.exists():
            os.replace(older, path.with_name(f"{path.name}.{n + 1}"))
    shutil.copyfile(path, path.with_name(f"{path.name}.1"))
    os.truncate(path, 0)
    return True
