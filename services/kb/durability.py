"""Makes an acknowledged write to the RocksDB-backed pyoxigraph store survive power loss, not only SIGKILL.

RocksDB appends every committed write to its write-ahead log (`NNNNNN.log` in the store
directory) before `Store.update` returns, which survives the process being killed; fdatasync of
the log (its data and size) also puts it on the disk. Normally only the newest log grows, so only
it is synced; when the set of logs changes, every log and the directory are synced. A log RocksDB
deletes meanwhile was flushed into (synced) table files, so it is skipped.
"""

from __future__ import annotations

import os
from pathlib import Path


def _sync(path: Path, data_only: bool) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        (os.fdatasync if data_only else os.fsync)(fd)
    finally:
        os.close(fd)


class WriteAheadLogSync:
    """Syncs the write-ahead log of the store in `store_dir` after each write."""

    def __init__(self, store_dir: Path) -> None:
        self.store_dir = Path(store_dir)
        self._logs: list[str] = []

    def sync(self) -> None:
        """Put every write so far on the disk."""
        logs = sorted(n for n in os.listdir(self.store_dir) if n.endswith(".log"))
        for name in logs if logs != self._logs else logs[-1:]:
            try:
                _sync(self.store_dir / name, data_only=True)
            except FileNotFoundError:
                continue
        if logs != self._logs:
            _sync(self.store_dir, data_only=False)
            self._logs = logs
