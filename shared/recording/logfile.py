"""Reading recorded MCAP logs: a summary (`srs log info`) and recovery of a file cut short by a crash."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from shared.recording.logcheck import BadLog, check_log, check_mcap_start, reading


@dataclass
class ChannelInfo:
    """One channel's count, time range and (for RPC channels) latencies."""

    topic: str
    schema: str
    count: int = 0
    latencies_ms: list[float] = field(default_factory=list)
    outcomes: dict[str, int] = field(default_factory=lambda: defaultdict(int))


def summarise(path: Path) -> dict[str, Any]:
    """Channels with counts and per-method latency p50/p99, time range, and the recorder's metadata."""
    check_log(path)
    channels: dict[int, ChannelInfo] = {}
    start = end = None
    with reading(path), open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            info = channels.get(channel.id)
            if info is None:
                info = channels[channel.id] = ChannelInfo(channel.topic, schema.name if schema else "")
            info.count += 1
            start = message.log_time if start is None else min(start, message.log_time)
            end = message.log_time if end is None else max(end, message.log_time)
            if info.schema.startswith("srs.Exchange."):
                rec = json.loads(message.data)
                info.latencies_ms.append(rec["latency_ms"])
                info.outcomes[rec["outcome"]] += 1
        f.seek(0)
        metadata = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    out = []
    for info in sorted(channels.values(), key=lambda c: c.topic):
        row: dict[str, Any] = {"topic": info.topic, "schema": info.schema, "count": info.count}
        if info.latencies_ms:
            a = np.asarray(info.latencies_ms)
            row |= {"p50_ms": float(np.percentile(a, 50)), "p99_ms": float(np.percentile(a, 99)), "outcomes": dict(info.outcomes)}
        out.append(row)
    return {"file": str(path), "messages": sum(c.count for c in channels.values()),
            "start_ns": start, "end_ns": end, "channels": out, "metadata": metadata}


def recover(src: Path, dst: Path) -> dict[str, int]:
    """Copy every complete record of a (possibly truncated) MCAP file into a valid, indexed one. The copy is
    written beside `dst` and renamed onto it at the end, so `dst` may be `src` and a failure loses nothing."""
    check_mcap_start(src)
    if not dst.parent.is_dir():
        raise BadLog(f"cannot write {dst}: there is no folder {dst.parent}")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{dst.name}.", suffix=".tmp", dir=dst.parent)
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as fout:
            counts = _copy_complete(src, fout)
        shutil.copymode(src, tmp)  # mkstemp made it private; the copy is as readable as the log it comes from
        os.replace(tmp, dst)
    finally:
        tmp.unlink(missing_ok=True)
    return counts


def _copy_complete(src: Path, fout: BinaryIO) -> dict[str, int]:
    """Write every complete record of `src` to `fout` as a new, indexed MCAP file; the counts of what was copied."""
    counts = {"schemas": 0, "channels": 0, "messages": 0, "metadata": 0}
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    with open(src, "rb") as fin:
        writer = Writer(fout, compression=CompressionType.ZSTD)
        writer.start(profile="srs", library="srs-recover")
        for record in _complete_records(fin):
            if isinstance(record, Schema) and record.id not in schema_ids:
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
                counts["schemas"] += 1
            elif isinstance(record, Channel) and record.id not in channel_ids:
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0), dict(record.metadata))
                counts["channels"] += 1
            elif isinstance(record, Message) and record.channel_id in channel_ids:
                writer.add_message(channel_ids[record.channel_id], record.log_time, record.data, record.publish_time, record.sequence)
                counts["messages"] += 1
            elif isinstance(record, Metadata):
                writer.add_metadata(record.name, dict(record.metadata))
                counts["metadata"] += 1
        writer.add_metadata("recovered", {"from": str(src), **{k: str(v) for k, v in counts.items()}})
        writer.finish()
    return counts


def _complete_records(f: BinaryIO):
    """Records of the stream up to the first one that is cut short or corrupt."""
    try:
        yield from StreamReader(f, skip_magic=False, emit_chunks=False).records
    except Exception:  # a cut-short tail fails in many ways (EOF, length, zstd): all mean "stop here"
        return
