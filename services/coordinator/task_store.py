"""The coordinator's durable journal: one file per task under its state directory (what the launcher gives it,
var/coordinator/tasks), rewritten atomically (write aside, fsync, rename, fsync the folder) after every step and
change of state, so a coordinator killed at any moment finds each task as it was after its last step."""

from __future__ import annotations

import contextlib
import logging
import os
import threading
from pathlib import Path

import msgspec

from services.coordinator.journal import Findings
from shared.messages.coordinator import StartRequest, TaskStatus

log = logging.getLogger(__name__)


class TaskRecord(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, kw_only=True):
    """What a restarted coordinator needs of a task: its request, its status (steps, state, result), what it
    learnt, its counters, how often it was resumed and the simulator (by boot id) it was driving."""

    request: StartRequest
    status: TaskStatus
    findings: Findings
    counts: dict[str, int]
    resumes: int = 0
    sim_boot: str = ""
    seq: int = 0
    """The number of the task's latest event: a resumed task numbers on from it."""
    left: bool = False
    """Whether its coordinator stopped cleanly and left the task to the next (else it crashed under it)."""


_decode = msgspec.json.Decoder(TaskRecord).decode


class TaskStore:
    """Task records as <task id>.json files in `folder`, the newest `keep` kept."""

    def __init__(self, folder: Path, keep: int) -> None:
        self.folder = folder
        self.keep = keep
        folder.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()

    def save(self, record: TaskRecord) -> None:
        """Replace the task's file by `record`, atomically and durably (a failed write is logged, the task goes on)."""
        path = self.folder / f"{record.status.task_id}.json"
        data = msgspec.json.encode(record)
        with self._lock:
            try:
                _write_durably(path, data)
            except OSError as exc:
                log.warning("task %s: journal not saved: %s", record.status.task_id, exc)

    def load(self) -> list[TaskRecord]:
        """Every readable record, oldest first (an unreadable file is logged and left alone)."""
        records = []
        for path in sorted(self.folder.glob("*.json"), key=lambda p: p.stat().st_mtime_ns):
            try:
                records.append(_decode(path.read_bytes()))
            except (OSError, msgspec.DecodeError) as exc:
                log.warning("%s: not a task record (%s); ignored", path, exc)
        return records

    def prune(self) -> None:
        """Forget the oldest records beyond `keep`."""
        with self._lock:
            paths = sorted(self.folder.glob("*.json"), key=lambda p: p.stat().st_mtime_ns)
            for path in paths[: max(0, len(paths) - self.keep)]:
                with contextlib.suppress(OSError):
                    path.unlink()


def _write_durably(path: Path, data: bytes) -> None:
    """Write `data` beside `path`, fsync it, rename it over `path` and fsync the folder: all or nothing."""
    tmp = path.with_suffix(".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)
    folder = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)
