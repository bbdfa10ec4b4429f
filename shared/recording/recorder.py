"""The recorder service: every exchange record and every publication on srs/v1/** into one MCAP file.

Zenoh callbacks only enqueue. One writer thread owns the file: it creates a channel per key (with a
JSON Schema asked of the service that owns the key), writes messages and closes a chunk at least
every `flush_s` seconds (0.1 by default), so a SIGKILL loses at most about that much, and what was still waiting
for its other half (pairing.py); the ledger dates each flush by what it made durable (`durable_ns`). Drops are counted two ways:
records the writer queue could not take, and gaps in each process's `seq` (lost before arriving); a restarted
recorder also counts what its predecessor received but never wrote, from the ledger kept beside the log (ledger.py).
An existing log is never overwritten: a restarted recorder continues in `<stem>-2.mcap` (and says so, in
its log, its `_health` and the new file's `continues` metadata). A file that cannot be written (full
disk) makes the recorder unhealthy; it cuts that file back to its last complete flush (a failed flush may have
left a whole chunk on the disk: rewritten elsewhere, it would be in the log twice), retries every second in a new
file, rewriting first what had been written since that flush, and is healthy again once that works.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import queue
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import msgspec
import zenoh
from mcap.writer import CompressionType, Writer

from shared.keys import PREFIX, RECORD_PREFIX
from shared.messages.backbone import SchemaReply, SchemaRequest
from shared.recording import validate
from shared.recording.ledger import Ledger, ledger_path
from shared.recording.pairing import PAIR_WINDOW_S, Item, Pairing
from shared.recording.schema import attached_log_time, exchange_schema
from shared.recording.topics import topic_schema
from shared.rpc import Client, RpcError
from shared.secure.profile import security_metadata
from shared.service import ServiceContext

log = logging.getLogger(__name__)
SCHEMA_TIMEOUT_S = 1.0
MAX_SEQ_RATE = 1_000_000  # records a second no process can exceed: a faster jump in `seq` is forged
MAX_BURST = 20_000  # an emitter's whole queue (10,000), twice


class _File:
    """One MCAP file being written, opened for creation only (an existing log is never overwritten)."""

    def __init__(self, path: Path, continues: Path | None) -> None:
        self.path = path
        self.channels: dict[str, int] = {}
        self.flushed = 0  # bytes of the file that a flush completed: everything before is whole records
        self.cut = False  # abandoned and cut back to `flushed`
        self.file = open(path, "xb")  # noqa: SIM115 - held while the file is written, closed by abandon/finish
        try:
            self.writer = Writer(self.file, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
            self.writer.start(profile="srs", library="srs-recorder")
            self.writer.add_metadata("security", security_metadata())
            if continues is not None:
                self.writer.add_metadata("continues", {"from": str(continues)})
        except BaseException:
            self.abandon()
            raise

    def flush(self) -> None:
        """Close the open chunk and hand it to the OS (where a full disk shows)."""
        self.writer.flush()
        self.file.flush()
        self.flushed = self.file.tell()

    def abandon(self) -> bool:
        """Close without finishing (the file cannot be written) and cut it back to its last complete flush, so it holds
        none of what is rewritten elsewhere; `srs log recover` reads what it keeps. A file no flush completed is
        removed. False if the cut failed (call again)."""
        try:
            self.file.close()
        except OSError:
            pass  # the buffer could not be written: closed all the same, and cut below
        try:
            if self.flushed:
                os.truncate(self.path, self.flushed)
            else:
                self.path.unlink(missing_ok=True)
        except OSError as exc:
            log.error("recorder: cannot cut %s back to its last flush (%s); retrying", self.path, exc)
            return False
        self.cut = True
        return True


def next_free(path: Path) -> Path:
    """`path` if nothing is there yet, else the first free `<stem>-N<suffix>` beside it (N = 2, 3, ...)."""
    candidate, n = path, 1
    while candidate.exists():
        n += 1
        candidate = path.with_name(f"{path.stem}-{n}{path.suffix}")
    return candidate


class Recorder:
    """Writes what arrives to an MCAP file; see the module docstring."""

    def __init__(self, session: zenoh.Session, path: Path, flush_s: float = 0.1, capacity: int = 100_000) -> None:
        self.flush_s = flush_s
        self.received = 0
        self.written = 0
        self._written_flushed = 0  # `written` at the last flush that completed
        self.dropped = 0
        self.gaps = 0
        self.refused = 0
        self.problem: str | None = None
        self._last_seq: dict[str, tuple[int, int]] = {}  # process -> (seq, when it arrived, ns)
        self._unflushed: list[tuple[Item, list[str] | None]] = []
        """Written since the last chunk reached the OS, each with the processes whose numbered records it holds (a
        joined record: both ends'); None for one held unwritten since the file failed."""
        self._broken: OSError | None = None  # why the file failed: what comes is held for the next one
        self._owners: dict[str, list[str]] = {}  # exchange id -> the processes whose records of it arrived
        self._taken_ns = 0  # when the last exchange record the writer took from the queue was received
        self._queue: queue.Queue[tuple[str, str, bytes, int] | None] = queue.Queue(capacity)
        self._schemas = Client(session, "recorder")  # not recorded: it would record its own schema look-ups
        path.parent.mkdir(parents=True, exist_ok=True)
        self.first = path
        self._ledger = Ledger(ledger_path(path))
        actual = next_free(path)
        if actual != path:
            log.warning("recorder: %s holds an earlier recorder's log; continuing in %s", path, actual)
        self._out = _File(actual, path if actual != path else None)
        self._stopping = threading.Event()
        self._pairs = Pairing()
        self._subs = [
            session.declare_subscriber(f"{RECORD_PREFIX}/**", lambda s: self._enqueue("exchange", s)),
            session.declare_subscriber(f"{PREFIX}/**", lambda s: self._enqueue("publication", s)),
        ]
        self._thread = threading.Thread(target=self._run, name="recorder-writer", daemon=True)
        self._thread.start()

    @property
    def path(self) -> Path:
        """The file being written now."""
        return self._out.path

    def _enqueue(self, kind: str, sample: zenoh.Sample) -> None:
        self.received += 1
        try:
            now = time.time_ns()
            if kind == "publication" and sample.attachment is not None:  # on the simulator's timeline: logged at its time
                now = validate.log_time(attached_log_time(sample.attachment.to_bytes()), now)
            self._queue.put_nowait((kind, str(sample.key_expr), sample.payload.to_bytes(), now))
        except queue.Full:
            self.dropped += 1

    def _run(self) -> None:
        last_flush = time.monotonic()
        while True:
            item: tuple[str, str, bytes, int] | tuple[()] | None  # () when nothing came: time to flush
            try:
                item = self._queue.get(timeout=min(self.flush_s, PAIR_WINDOW_S / 4) if len(self._pairs) else self.flush_s)
            except queue.Empty:
                item = ()
            if item is None or (self._stopping.is_set() and self.problem):
                if item is None:
                    self._release(self._pairs.due(everything=True))
                break
            if item:
                self._arrive(item)
            self._release(self._pairs.due())
            if self._broken is None and self._unflushed and time.monotonic() - last_flush >= self.flush_s:
                try:
                    self._out.flush()
                    self._on_disk()
                except OSError as exc:
                    self._broken = exc
                last_flush = time.monotonic()
            if self._broken is not None:
                self._continue_elsewhere()
                last_flush = time.monotonic()

    def _arrive(self, item: tuple[str, str, bytes, int]) -> None:
        """Check an exchange record and count its process's gaps now; hold it for its other half (pairing.py)."""
        if item[0] != "exchange":
            self._put(item)
            return
        self._taken_ns = item[3]
        try:
            rec = validate.exchange(item[1], item[2], item[3])
            self._count_gap(rec.process, rec.seq, item[3])
        except validate.Refused as exc:
            self._refuse(item[0], item[1], str(exc))
            return
        self._owners.setdefault(rec.id, []).append(rec.process)
        self._release(self._pairs.arrive(rec, item))

    def _release(self, items: Iterator[tuple[str, str, bytes, int]]) -> None:
        for item in items:
            self._put(item)

    def _on_disk(self) -> None:
        """The records written so far reached the OS: account for them in the ledger, and save it with the time before
        which all that was received is on disk: now if the queue is empty, else when the last record taken from it was
        received; earlier if a record still waits for its other half (only the writer thread takes and writes)."""
        self._ledger.written(p for _, owners in self._unflushed for p in owners or ())
        self._unflushed.clear()
        self._written_flushed = self.written
        durable = time.time_ns() if self._queue.empty() else self._taken_ns
        if (held := self._pairs.oldest_ns()) is not None:
            durable = min(durable, held)
        self._ledger.save(durable)

    def _put(self, item: Item, owners: list[str] | None = None) -> None:
        """Write one record (refusing a bad one); once the file failed (an OSError, maybe in the chunk this record
        closed), the record is held with those written since the last flush, for the next file. `owners`: those of
        a record written before, to a file that failed."""
        if self._broken is None:
            try:
                taken = self._write(*item)
                owners = taken if owners is None else owners
            except validate.Refused as exc:
                self._refuse(item[0], item[1], str(exc))
                return
            except OSError as exc:
                self._broken = exc
            except Exception:
                log.exception("recorder: could not write a %s on %s", item[0], item[1][:200])
                return
        self._unflushed.append((item, owners))

    def _continue_elsewhere(self) -> None:
        """The file cannot be written (disk full, ...): unhealthy until it is cut back to its last flush and a new file
        takes every record written since; retried every second, while what arrives meanwhile waits in the queue (or
        is dropped, counted)."""
        broken = failed = self._out
        log.error("recorder: cannot write %s: %s; records wait until a new file can be written", broken.path, self._broken)
        pending = self._hold(failed)
        while not self._stopping.wait(1.0):
            if not failed.cut and not failed.abandon():
                continue
            try:
                attempt = _File(next_free(self.first), broken.path)
            except OSError as again:
                self.problem = f"cannot start a new log beside {broken.path}: {again}"
                continue
            self._out, self._broken = attempt, None
            for item, owners in pending:
                self._put(item, owners)
            if self._broken is None:
                try:
                    attempt.flush()
                    self._on_disk()
                except OSError as again:
                    self._broken = again
            if self._broken is None:
                log.warning("recorder: continuing in %s after %s", attempt.path, broken.path)
                self.problem = None
                return
            pending, failed = self._hold(attempt), attempt
        self._unflushed = pending  # stopping: these never reached the disk

    def _hold(self, failed: _File) -> list[tuple[Item, list[str] | None]]:
        """`failed` cannot be written: cut it back to its last flush; what was written to it since and what came after,
        to be written again in the next file."""
        self.problem = f"cannot write {failed.path}: {self._broken}"
        pending, self._unflushed = self._unflushed, []
        self.written = self._written_flushed
        failed.abandon()
        return pending

    def _refuse(self, kind: str, key: str, why: str) -> None:
        """Count a refused record; log the first ones and then one in a hundred, so a flood cannot fill the disk."""
        self.refused += 1
        if self.refused <= 20 or self.refused % 100 == 0:
            log.warning("recorder: refused a %s on %s (%d refused so far): %s", kind, key[:200], self.refused, why)

    def _write(self, kind: str, key: str, data: bytes, recv_ns: int) -> list[str]:
        """Write one record; the processes whose numbered records it holds (for the ledger)."""
        owners: list[str] = []
        if kind == "exchange":
            head = validate.exchange(key, data, recv_ns)
            channel = self._channel(head.key, lambda: self._method_schema(head.callee, head.method))
            log_time, publish_time = head.reply_ns, head.request_ns
        else:
            validate.publication(data)
            channel = self._channel(key, lambda: self._topic_schema(key))
            log_time = publish_time = recv_ns
        self._out.writer.add_message(channel, log_time=log_time, data=data, publish_time=publish_time)
        self.written += 1
        if kind == "exchange":
            owners = self._take_owners(head.id, head.process, head.side == "both")
        return owners

    def _take_owners(self, rid: str, process: str, joined: bool) -> list[str]:
        """The processes whose records of exchange `rid` a written record holds: both ends' for a joined one."""
        if joined:
            return self._owners.pop(rid, [process])
        left = self._owners.get(rid, [])
        if process in left:
            left.remove(process)
        if not left:
            self._owners.pop(rid, None)
        return [process]

    def _count_gap(self, process: str, seq: int, recv_ns: int) -> None:
        """Count the records lost between two of a process's records. The first one this recorder sees is where
        it joined, not a loss; a process that restarts starts again at 1; a jump faster than any process can send
        is forged and refused (it would count a billion losses and hide real ones)."""
        if (last := self._last_seq.get(process)) is None:
            self._last_seq[process] = (seq, recv_ns)
            self.gaps += self._ledger.joined(process, seq)  # what the recorder before this one lost of it
            return
        last_seq, last_ns = last
        if seq <= last_seq:
            self.gaps += seq - 1  # restarted: what it sent before this one went missing
            self._ledger.restarted(process, seq)
        elif seq - last_seq - 1 > MAX_SEQ_RATE * max(recv_ns - last_ns, 0) / 1e9 + MAX_BURST:
            raise validate.Refused(f"seq jumps from {last_seq} to {seq}")
        else:
            self.gaps += seq - last_seq - 1
            self._ledger.arrived(process, seq, seq - last_seq - 1)
        self._last_seq[process] = (seq, recv_ns)

    def _channel(self, topic: str, schema: Any) -> int:
        channels = self._out.channels
        if (cid := channels.get(topic)) is None:
            name, body = schema()
            sid = self._out.writer.register_schema(name, "jsonschema", json.dumps(body).encode())
            cid = channels[topic] = self._out.writer.register_channel(topic, "json", sid)
        return cid

    def _ask(self, service: str, req: SchemaRequest) -> SchemaReply | None:
        try:
            return self._schemas.call(service, "_schema", req, SchemaReply, timeout=SCHEMA_TIMEOUT_S)
        except RpcError as exc:
            log.info("recorder: no schema from %s (%s); writing a generic one", service, exc.message)
            return None

    def _method_schema(self, service: str, method: str) -> tuple[str, dict[str, Any]]:
        got = self._ask(service, SchemaRequest(method=method))
        request, reply = (got.request, got.reply) if got else (None, None)
        return f"srs.Exchange.{service}.{method}", exchange_schema(request, reply)

    def _topic_schema(self, key: str) -> tuple[str, dict[str, Any]]:
        return topic_schema(self._schemas, key, SCHEMA_TIMEOUT_S)

    def stats(self) -> dict[str, Any]:
        return {"file": str(self.path), "first_file": str(self.first), "received": self.received,
                "written": self.written, "dropped": self.dropped, "gaps": self.gaps, "refused": self.refused, "joined": self._pairs.joined,
                "channels": len(self._out.channels)}

    def close(self) -> None:
        """Write what is queued, the drop counters as metadata, and the summary."""
        for sub in self._subs:
            sub.undeclare()
        self._stopping.set()
        try:
            self._queue.put(None, timeout=1.0)
        except queue.Full:
            pass  # the writer is stuck on a full disk and sees `_stopping`
        self._thread.join(timeout=10)
        if self._broken is None:
            try:
                self._out.writer.add_metadata("recorder", {k: str(v) for k, v in self.stats().items()})
                self._out.writer.finish()
                self._out.file.close()
                self._on_disk()
                return
            except OSError as exc:
                self._broken = exc
        log.error("recorder: could not finish %s (%s), %d records never reached the disk; `srs log recover` reads what "
                  "it holds", self.path, self._broken, len(self._unflushed))
        with contextlib.suppress(OSError):
            self._out.file.close()  # nothing is written elsewhere: what reached the disk stays


def default_log_path(root: Path) -> Path:
    """var/logs/srs-YYYYmmdd-HHMMSS.mcap under `root`."""
    return root / "logs" / time.strftime("srs-%Y%m%d-%H%M%S.mcap")


class RecorderOptions(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """What `--option` may set on the recorder."""

    log: str = ""
    """The MCAP file to write ('': var/logs/srs-<time>.mcap)."""
    flush_s: float = 0.1
    """Longest time between chunk flushes: what a killed recorder loses at most (with what waits for its other half)."""


def build(ctx: ServiceContext) -> None:
    """The recorder as a service: option `log` names the file (default under var/logs/)."""
    options = ctx.typed_options(RecorderOptions)
    path = Path(options.log) if options.log else default_log_path(ctx.data_dir.parent)
    rec = Recorder(ctx.session, path, flush_s=options.flush_s)
    ctx.health_extra = rec.stats
    ctx.health_problem = lambda: rec.problem
    ctx.on_close(rec.close)
