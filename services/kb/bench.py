"""`srs bench kb`: location_of latency in-process (against the raw on-disk store as baseline) and over Zenoh,
and durable updates per second (against the disk's raw fsync rate as baseline)."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from pyoxigraph import RdfFormat, Store

from services.kb import reads
from services.kb.knowledge_base import KnowledgeBase
from shared.bench import emit, percentiles, time_calls
from shared.messages.kb import LocationRequest, Moved, ObjectInfo, Reset


def _disk_copy(kb: KnowledgeBase, path: Path) -> Store:
    """A RocksDB store holding the same data, for the read baseline without the in-memory mirror."""
    disk = Store(str(path))
    disk.load(kb.sparql_snapshot()[1], RdfFormat.N_QUADS)
    return disk


def _fsyncs_per_s(path: Path, n: int) -> float:
    """Appends of 100 bytes, each fsynced, per second in `path`'s file system: the ceiling of durable writes."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
    try:
        t0 = time.perf_counter()
        for _ in range(n):
            os.write(fd, b"x" * 100)
            os.fsync(fd)
        return n / (time.perf_counter() - t0)
    finally:
        os.close(fd)


def _over_zenoh(n: int, store: Path) -> dict[str, float]:
    """location_of latency through a loopback router to a served KB (the backbone is imported only here)."""
    from services.kb.service import build
    from shared.testing import rpc_client, running_router, running_service

    with running_router() as endpoint, running_service("kb", build, endpoint, options={"store": str(store)}), \
            rpc_client(endpoint, caller="bench") as client:
        return percentiles(time_calls(lambda: client.call("kb", "location_of", LocationRequest("MilkBox0"), ObjectInfo), n))


def run(n: int, updates: int, zenoh: bool) -> dict:
    """Measure and return the figures."""
    figures: dict = {"targets": {"location_of_in_process_p50_ms": 1.0, "durable_updates_per_s": 500}}
    with tempfile.TemporaryDirectory(prefix="kb-bench-") as tmp:
        kb = KnowledgeBase(Path(tmp) / "store")
        kb.reset(Reset("ipa-kitchen"))
        figures["location_of_in_process"] = percentiles(time_calls(lambda: kb.location_of("MilkBox0"), n))
        disk = _disk_copy(kb, Path(tmp) / "baseline")
        figures["location_of_on_disk_store_baseline"] = percentiles(
            time_calls(lambda: reads.object_info(disk, "MilkBox0"), n))
        t0 = time.perf_counter()
        for i in range(updates):
            kb.update(Moved("Table0" if i % 2 else "home"))
        figures["durable_updates_per_s"] = updates / (time.perf_counter() - t0)
        figures["raw_fsyncs_per_s_baseline"] = _fsyncs_per_s(Path(tmp) / "fsync-probe", updates)
        kb.close()
        if zenoh:
            figures["location_of_over_zenoh"] = _over_zenoh(n, Path(tmp) / "served")
    return figures


def bench_kb(n: int, updates: int, zenoh: bool) -> None:
    """Print the figures, then the JSON line."""
    emit("kb", run(n, updates, zenoh))
