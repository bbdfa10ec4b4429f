"""The KB's data: a pyoxigraph store on disk (the durable record) mirrored by an in-memory store for reads.

RocksDB lookups cost tens of microseconds each, so reads go to the in-memory mirror, loaded
from disk on open; every write is applied to the disk store, synced, then to the mirror.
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
        self.memory.load(self._disk.dump(format=RdfFormat.N_QUADS), RdfFormat.N_QUADS)

    def apply(self, update: str) -> None:
        """Run one SPARQL update atomically on disk, make it durable, then mirror it."""
        self._disk.update(update)
        self._wal.sync()
        self.memory.update(update)

    def close(self) -> None:
        """Release the disk store (its lock file) and the mirror."""
        del self._disk, self.memory
