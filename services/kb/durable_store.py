"""The KB's data: a pyoxigraph store on disk (the durable record) mirrored by an in-memory store for reads.

RocksDB lookups cost tens of microseconds each, so reads go to the in-memory mirror, loaded
from disk on open; every write is applied to the disk store, synced, then to the mirror.
RocksDB refuses every write after one failed (a full disk) until it is reopened: so after a failure
the next write first reopens the disk store and reloads the mirror from it (what is on disk is the
truth); until that works, `problem` says why the KB is unhealthy.
"""

from __future__ import annotations

from pathlib import Path

from pyoxigraph import RdfFormat, Store

from services.kb.durability import WriteAheadLogSync


class DurableStore:
    """Disk store plus in-memory mirror; the caller serialises `apply` calls."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self._disk = Store(str(self.path))
        self._wal = WriteAheadLogSync(self.path)
        self.memory = Store()
        self.problem: str | None = None
        self._mirror()

    def _mirror(self) -> None:
        self.memory.clear()
        self.memory.load(self._disk.dump(format=RdfFormat.N_QUADS), RdfFormat.N_QUADS)

    def reopen(self) -> None:
        """After a failed write: reopen the disk store and reload the mirror from it (OSError if it cannot)."""
        try:
            del self._disk  # releases RocksDB's lock: the only reference
            self._disk = Store(str(self.path))
            self._wal = WriteAheadLogSync(self.path)
            self._mirror()
        except OSError as exc:
            self.problem = f"the store cannot be reopened: {exc}"
            raise

    def apply(self, update: str) -> None:
        """Run one SPARQL update atomically on disk, make it durable, then mirror it; OSError if the disk
        store cannot take it (then `problem` is set until a later write works)."""
        try:
            self._disk.update(update)
            self._wal.sync()
        except OSError as exc:
            self.problem = f"the store cannot write: {exc}"
            raise
        self.problem = None
        self.memory.update(update)

    def close(self) -> None:
        """Release the disk store (its lock file) and the mirror."""
        del self._disk, self.memory
