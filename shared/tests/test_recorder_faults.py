"""The recorder under faults, with real processes: a restart continues in a new file (the old log stays),
records made while no recorder runs wait and arrive, the counters count what is lost and only that, a
forged `seq` is refused, and a full disk makes it unhealthy until space is back, losing nothing."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import time
import uuid
from pathlib import Path

import msgspec
import pytest
from mcap.reader import make_reader

from shared.keys import record_key
from shared.messages.backbone import Health, HealthRequest
from shared.messages.record import Exchange
from shared.recording import recorder
from shared.recording.emitter import ExchangeEmitter
from shared.recording.ledger import durable_ns
from shared.recording.logfile import recover
from shared.testing import fill_disk, mounted_tmpfs, rpc_client, running_service, spawn_service, stop_process, wait_alive
from shared.testing import until as _until
from shared.tests.conftest import ECHO_REGISTRY
from shared.tests.echo_service import Echo, build
from shared.zconfig import open_client

RECORD_WAY_NS = 1_000_000_000
"""How long after its call ended a record may still be on its way to the recorder (the emitter's drain, the router,
the recorder's queue), on a loaded machine."""


def _health(router: str) -> Health:
    with rpc_client(router) as c:
        return c.call("recorder", "_health", HealthRequest(), Health)


def _echo_records(path: Path) -> list[dict]:
    """The echo exchange records in a log, recovering it first if it was cut short (an empty file, which the disk
    filled before its first byte, holds none: recover refuses it as not a log)."""
    if path.stat().st_size == 0:
        return []
    fixed = path.with_name(path.stem + ".fixed.mcap")
    recover(path, fixed)
    with open(fixed, "rb") as f:
        return [json.loads(m.data) for _, c, m in make_reader(f).iter_messages() if c.topic == "srs/v1/echo/echo"]


def _echo_ns(path: Path) -> list[int]:
    """The request numbers of the echo exchanges in a log."""
    return sorted(r["request"]["n"] for r in _echo_records(path))


def _assert_each_record_once(paths: list[Path], calls: int) -> None:
    """Both ends' records of each of `calls` echo calls (numbered from 0) are in the files, each exactly once: joined
    in one record, or as its two halves when one came too late to be joined (a loaded machine)."""
    halves = [(r["request"]["n"], r["id"], side) for p in paths for r in _echo_records(p)
              for side in (("caller", "callee") if r.get("side") == "both" else (r.get("side", "caller"),))]
    assert len(halves) == len(set(halves)), sorted(h for h in halves if halves.count(h) > 1)
    assert sorted(n for n, _, _ in halves) == sorted(2 * list(range(calls)))


def _spawn_recorder(router: str, log: Path, root: Path) -> subprocess.Popen:
    proc = spawn_service("recorder", router, {"log": str(log), "flush_s": "0.2"}, registry=ECHO_REGISTRY, data_root=root)
    wait_alive(router, "recorder", 30)
    return proc


def test_a_restarted_recorder_keeps_the_old_log_and_nothing_made_meanwhile_is_lost(router, tmp_path):
    log = tmp_path / "run.mcap"
    first = _spawn_recorder(router, log, tmp_path)
    second = None
    try:
        with running_service("echo", build, router), running_service("caller", lambda ctx: None, router) as caller:
            for i in range(20):
                caller.client.call("echo", "echo", Echo("x", i), Echo)
            _until(lambda: _health(router).extra["written"] >= 20, what="20 written")
            time.sleep(0.5)  # on disk: flushed more than a flush period ago
            os.kill(first.pid, signal.SIGKILL)
            first.wait(10)
            wait_alive(router, "recorder", 10, present=False)
            for i in range(20, 26):  # no recorder runs: these wait in the caller's emitter
                caller.client.call("echo", "echo", Echo("x", i), Echo)
            assert caller.emitter.waiting >= 6 and caller.emitter.dropped == 0
            second = _spawn_recorder(router, log, tmp_path)
            for i in range(26, 30):
                caller.client.call("echo", "echo", Echo("x", i), Echo)
            h = _until(lambda: (h := _health(router)).extra["written"] >= 10 and h, what="the rest written")
        assert h.extra["file"] == str(tmp_path / "run-2.mcap") and h.extra["first_file"] == str(log)
        assert h.extra["gaps"] == 0 and h.extra["dropped"] == 0
    finally:
        stop_process(first)
        if second is not None:
            stop_process(second)
    assert _echo_ns(log) == list(range(20))
    assert _echo_ns(tmp_path / "run-2.mcap") == list(range(20, 30))
    with open(tmp_path / "run-2.mcap", "rb") as f:
        meta = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    assert meta["continues"] == {"from": str(log)}


def test_records_a_killed_recorder_had_not_written_are_counted_lost_by_the_next(router, tmp_path):
    log = tmp_path / "run.mcap"
    first = spawn_service("recorder", router, {"log": str(log), "flush_s": "2"}, registry=ECHO_REGISTRY, data_root=tmp_path)
    wait_alive(router, "recorder", 30)
    second = None
    polls = 0
    try:
        with running_service("echo", build, router), running_service("caller", lambda ctx: None, router) as caller:
            for i in range(10):
                caller.client.call("echo", "echo", Echo("x", i), Echo)
            _until(lambda: (tmp_path / "run.mcap.seqs").exists(), what="the first flush and its ledger")
            for i in range(10, 20):  # received, not yet flushed when the recorder dies
                caller.client.call("echo", "echo", Echo("x", i), Echo)

            def written() -> bool:
                nonlocal polls
                polls += 1
                return _health(router).extra["written"] >= 20
            _until(written, what="20 written")
            os.kill(first.pid, signal.SIGKILL)
            first.wait(10)
            wait_alive(router, "recorder", 10, present=False)
            second = _spawn_recorder(router, log, tmp_path)
            for i in range(20, 25):
                caller.client.call("echo", "echo", Echo("x", i), Echo)
            h = _until(lambda: (h := _health(router)).extra["written"] >= 5 and h, what="the rest written")
    finally:
        stop_process(first)
        if second is not None:
            stop_process(second)
    kept = _echo_ns(log) + _echo_ns(tmp_path / "run-2.mcap")
    lost = 25 - len(kept)
    assert lost >= 10 and kept[-5:] == list(range(20, 25))
    # each lost call is two records (the caller's and the echo's); the dead recorder's own records of the health
    # polls it served after its last flush are lost too
    assert 2 * lost <= h.extra["gaps"] <= 2 * lost + polls + 2


def test_a_killed_recorder_loses_only_what_came_after_the_time_its_ledger_says_was_on_disk(router, tmp_path):
    """Calls back to back, the recorder killed (SIGKILL) among them: the calls missing from the logs are the last
    ones before the kill, every one ended after the ledger's `durable_ns` (less the way of a record to the recorder),
    and the next recorder counts their records lost."""
    log = tmp_path / "run.mcap"
    first = spawn_service("recorder", router, {"log": str(log)}, registry=ECHO_REGISTRY, data_root=tmp_path)
    wait_alive(router, "recorder", 30)
    second = None
    ended: list[int] = []
    try:
        with running_service("echo", build, router), running_service("caller", lambda ctx: None, router) as caller:
            started = time.monotonic()
            while time.monotonic() - started < 1.5 or not (tmp_path / "run.mcap.seqs").exists():
                caller.client.call("echo", "echo", Echo("x", len(ended)), Echo)
                ended.append(time.time_ns())
                time.sleep(0.005)
            os.kill(first.pid, signal.SIGKILL)
            kill_ns = time.time_ns()
            first.wait(10)
            durable = durable_ns(tmp_path / "run.mcap.seqs")
            second = _spawn_recorder(router, log, tmp_path)
            caller.client.call("echo", "echo", Echo("x", len(ended)), Echo)
            h = _until(lambda: (h := _health(router)).extra["written"] >= 1 and h, what="the next recorder writing")
    finally:
        stop_process(first)
        if second is not None:
            stop_process(second)
    kept = set(_echo_ns(log))
    lost = [n for n in range(len(ended)) if n not in kept]
    assert 0 < durable <= kill_ns and kept.issuperset(range(min(lost, default=len(ended))))  # lost: only a tail
    assert all(ended[n] >= durable - RECORD_WAY_NS for n in lost), (lost, [(durable - ended[n]) / 1e9 for n in lost])
    assert h.extra["gaps"] == 2 * len(lost)  # the caller's and the echo's record of each


def _forged(process: str, seq: int) -> bytes:
    now = time.time_ns()
    return msgspec.json.encode(Exchange(id=uuid.uuid4().hex, caller=process, callee="echo", method="echo",
                                        key="srs/v1/echo/echo", request_ns=now, reply_ns=now, latency_ms=0.1,
                                        outcome="ok", request=msgspec.Raw(b"{}"), process=process, seq=seq))


def test_gaps_count_lost_records_and_a_forged_seq_is_refused(router, tmp_path):
    with running_service("recorder", recorder.build, router, {"log": str(tmp_path / "g.mcap")}):
        s = open_client(router)
        try:
            pub = s.declare_publisher(record_key("forger"))
            for seq in (1, 2, 5, 999_999_999, 6):  # 3 and 4 are lost; the jump to a billion is forged
                pub.put(_forged("forger", seq))
                time.sleep(0.05)
            h = _until(lambda: (h := _health(router)).extra["written"] + h.extra["refused"] >= 5 and h)
        finally:
            s.close()
    assert (h.extra["gaps"], h.extra["refused"], h.extra["written"]) == (2, 1, 4)


def test_records_no_recorder_ever_takes_count_as_dropped(router):
    s = open_client(router)
    try:
        em = ExchangeEmitter(s, "lonely")
        for _ in range(3):
            em.emit(msgspec.json.decode(_forged("lonely", 0), type=Exchange))
        time.sleep(0.1)
        assert (em.sent, em.waiting, em.dropped) == (0, 3, 0)
        em.close(timeout=0.2)
        assert (em.sent, em.dropped) == (0, 3)
    finally:
        s.close()


@pytest.fixture
def small_disk(tmp_path):
    """A 4 MB tmpfs of our own, unmounted afterwards."""
    with mounted_tmpfs(tmp_path, 4) as mnt:
        yield mnt


def test_a_full_disk_makes_the_recorder_unhealthy_until_space_is_back_and_loses_nothing(router, tmp_path, small_disk):
    log = small_disk / "full.mcap"
    proc = _spawn_recorder(router, log, tmp_path)
    try:
        with running_service("echo", build, router), running_service("caller", lambda ctx: None, router) as caller:
            for i in range(10):
                caller.client.call("echo", "echo", Echo("x", i), Echo)
            _until(lambda: _health(router).extra["written"] >= 10)
            time.sleep(0.5)  # on disk: flushed more than a flush period ago
            filler = fill_disk(small_disk)
            for i in range(10, 200):
                caller.client.call("echo", "echo", Echo("y" * 200, i), Echo)
            sick = _until(lambda: (h := _health(router)) and not h.healthy and h, what="unhealthy")
            assert "No space left" in sick.problem
            filler.unlink()
            well = _until(lambda: (h := _health(router)).healthy and h.extra["written"] >= 200 and h, what="healthy")
            assert well.extra["file"] == str(small_disk / "full-2.mcap") and well.extra["dropped"] == 0
            time.sleep(0.5)
        assert proc.poll() is None
    finally:
        stop_process(proc)
    _assert_each_record_once([log, small_disk / "full-2.mcap"], 200)


def _settled_size(path: Path, quiet_s: float = 0.6) -> int:
    """The size of `path` once it has not grown for `quiet_s` (the recorder's last flush is done)."""
    size, since = path.stat().st_size, time.monotonic()
    while time.monotonic() - since < quiet_s:
        time.sleep(0.05)
        if (now := path.stat().st_size) != size:
            size, since = now, time.monotonic()
    return size


MESSAGE_INDEX_BYTES = 31
"""The message index after a chunk of one message on one channel: opcode, length, channel, array length, one entry."""


def test_a_flush_cut_after_its_chunk_reached_the_disk_writes_each_record_once(router, tmp_path):
    """The recorder's file may grow no further than a chosen byte (RLIMIT_FSIZE, set on the running process): just
    past the end of the next chunk, so the chunk reaches the disk whole and the index after it does not. The next
    file must not hold that chunk's record again, and nothing is lost: each call is in the log exactly once."""
    log = tmp_path / "run.mcap"
    proc = _spawn_recorder(router, log, tmp_path)
    try:
        with running_service("echo", build, router), running_service("caller", lambda ctx: None, router) as caller:
            sizes = []
            for i in range(4):  # one call a flush: each flush writes one chunk of one record and its index
                caller.client.call("echo", "echo", Echo("x", i), Echo)
                sizes.append(_settled_size(log))
            chunk = (sizes[-1] - sizes[-3]) // 2 - MESSAGE_INDEX_BYTES
            assert abs((sizes[-1] - sizes[-2]) - (sizes[-2] - sizes[-3])) <= 8, sizes  # alike: the next one is as long
            resource.prlimit(proc.pid, resource.RLIMIT_FSIZE, (sizes[-1] + chunk + 15, resource.RLIM_INFINITY))  # mid-index
            caller.client.call("echo", "echo", Echo("x", 4), Echo)
            _until(lambda: (tmp_path / "run-2.mcap").exists(), what="the next file")
            assert log.stat().st_size == sizes[-1]  # cut back to its last complete flush
            resource.prlimit(proc.pid, resource.RLIMIT_FSIZE, (resource.RLIM_INFINITY,) * 2)
            for i in range(5, 8):
                caller.client.call("echo", "echo", Echo("x", i), Echo)
            _until(lambda: (h := _health(router)).healthy and h.extra["written"] >= 4, what="healthy, writing")
            time.sleep(0.5)
    finally:
        stop_process(proc)
    _assert_each_record_once([log, tmp_path / "run-2.mcap"], 8)
