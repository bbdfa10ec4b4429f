"""The recorder service: every exchange record and every publication on srs/v1/** into one MCAP file.

Zenoh callbacks only enqueue. One writer thread owns the file: it creates a channel per key (with a
JSON Schema asked of the service that owns the key), writes messages and closes a chunk at least
every `flush_s` seconds, so a SIGKILL loses at most about that much. Drops are counted two ways:
records the writer queue could not take, and gaps in each process's `seq` (lost before arriving).
"""

from __future__ import annotations

import json
import logging
import queue
import threading
import time
from pathlib import Path
from typing import Any

import msgspec
import zenoh
from mcap.writer import CompressionType, Writer

from shared.keys import PREFIX, RECORD_PREFIX
from shared.messages.backbone import SchemaReply, SchemaRequest
from shared.recording import validate
from shared.recording.schema import exchange_schema
from shared.rpc import Client, RpcError
from shared.service import ServiceContext

log = logging.getLogger(__name__)
SCHEMA_TIMEOUT_S = 1.0
GENERIC_MESSAGE = {"type": "object", "additionalProperties": True}


class Recorder:
    """Writes what arrives to an MCAP file; see the module docstring."""

    def __init__(self, session: zenoh.Session, path: Path, flush_s: float = 0.5, capacity: int = 100_000) -> None:
        self.path = path
        self.flush_s = flush_s
        self.received = 0
        self.written = 0
        self.dropped = 0
        self.gaps = 0
        self.refused = 0
        self._last_seq: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._queue: queue.Queue[tuple[str, str, bytes, int] | None] = queue.Queue(capacity)
        self._schemas = Client(session, "recorder")  # not recorded: it would record its own schema look-ups
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(path, "wb")  # noqa: SIM115 - held for the recorder's life, closed in close()
        self._writer = Writer(self._file, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        self._writer.start(profile="srs", library="srs-recorder")
        self._subs = [
            session.declare_subscriber(f"{RECORD_PREFIX}/**", lambda s: self._enqueue("exchange", s)),
            session.declare_subscriber(f"{PREFIX}/**", lambda s: self._enqueue("publication", s)),
        ]
        self._thread = threading.Thread(target=self._run, name="recorder-writer", daemon=True)
        self._thread.start()

    def _enqueue(self, kind: str, sample: zenoh.Sample) -> None:
        self.received += 1
        try:
            self._queue.put_nowait((kind, str(sample.key_expr), sample.payload.to_bytes(), time.time_ns()))
        except queue.Full:
            self.dropped += 1

    def _run(self) -> None:
        last_flush = time.monotonic()
        dirty = False
        while True:
            item: tuple[str, str, bytes, int] | tuple[()] | None  # () when nothing came: time to flush
            try:
                item = self._queue.get(timeout=self.flush_s)
            except queue.Empty:
                item = ()
            if item is None:
                break
            if item:
                try:
                    self._write(*item)
                    dirty = True
                except validate.Refused as exc:
                    self._refuse(item[0], item[1], str(exc))
                except Exception:
                    log.exception("recorder: could not write a %s on %s", item[0], item[1][:200])
            if dirty and time.monotonic() - last_flush >= self.flush_s:
                try:
                    self._writer.flush()
                except Exception:
                    log.exception("recorder: could not close a chunk")
                dirty, last_flush = False, time.monotonic()

    def _refuse(self, kind: str, key: str, why: str) -> None:
        """Count a refused record; log the first ones and then one in a hundred, so a flood cannot fill the disk."""
        self.refused += 1
        if self.refused <= 20 or self.refused % 100 == 0:
            log.warning("recorder: refused a %s on %s (%d refused so far): %s", kind, key[:200], self.refused, why)

    def _write(self, kind: str, key: str, data: bytes, recv_ns: int) -> None:
        if kind == "exchange":
            head = validate.exchange(key, data, recv_ns)
            self._count_gap(head.process, head.seq)
            channel = self._channel(head.key, lambda: self._method_schema(head.callee, head.method))
            log_time, publish_time = head.reply_ns, head.request_ns
        else:
            validate.publication(data)
            channel = self._channel(key, lambda: self._topic_schema(key))
            log_time = publish_time = recv_ns
        self._writer.add_message(channel, log_time=log_time, data=data, publish_time=publish_time)
        self.written += 1

    def _count_gap(self, process: str, seq: int) -> None:
        last = self._last_seq.get(process, 0)
        if seq > last + 1:
            self.gaps += seq - last - 1
        self._last_seq[process] = seq  # a restarted process starts again at 1

    def _channel(self, topic: str, schema: Any) -> int:
        if (cid := self._channels.get(topic)) is None:
            name, body = schema()
            sid = self._writer.register_schema(name, "jsonschema", json.dumps(body).encode())
            cid = self._channels[topic] = self._writer.register_channel(topic, "json", sid)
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
        service, _, topic = key.removeprefix(PREFIX + "/").partition("/")
        got = self._ask(service, SchemaRequest(topic=topic)) if topic else None
        name = got.names[0] if got and got.names else "message"
        return f"srs.{service}.{name}", (got.message if got and got.message else GENERIC_MESSAGE)

    def stats(self) -> dict[str, Any]:
        return {"file": str(self.path), "received": self.received, "written": self.written,
                "dropped": self.dropped, "gaps": self.gaps, "refused": self.refused, "channels": len(self._channels)}

    def close(self) -> None:
        """Write what is queued, the drop counters as metadata, and the summary."""
        for sub in self._subs:
            sub.undeclare()
        self._queue.put(None)
        self._thread.join(timeout=10)
        self._writer.add_metadata("recorder", {k: str(v) for k, v in self.stats().items()})
        self._writer.finish()
        self._file.close()


def default_log_path(root: Path) -> Path:
    """var/logs/srs-YYYYmmdd-HHMMSS.mcap under `root`."""
    return root / "logs" / time.strftime("srs-%Y%m%d-%H%M%S.mcap")


class RecorderOptions(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """What `--option` may set on the recorder."""

    log: str = ""
    """The MCAP file to write ('': var/logs/srs-<time>.mcap)."""
    flush_s: float = 0.5
    """Longest time between chunk flushes: what a killed recorder loses at most."""


def build(ctx: ServiceContext) -> None:
    """The recorder as a service: option `log` names the file (default under var/logs/)."""
    options = ctx.typed_options(RecorderOptions)
    path = Path(options.log) if options.log else default_log_path(ctx.data_dir.parent)
    rec = Recorder(ctx.session, path, flush_s=options.flush_s)
    ctx.health_extra = rec.stats
    ctx.on_close(rec.close)
