"""What the recorder accepts: a record is checked whole (types, names, ranges, sizes) before it is
written, because anyone who can publish on srs-rec/v1/** could otherwise poison the log or, with a
time the MCAP writer cannot pack (reply_ns = -1), stop it. A refused record is counted and logged."""

from __future__ import annotations

import math
import re

import msgspec

from shared.keys import RECORD_PREFIX, method_key
from shared.messages.record import Exchange

MAX_RECORD_BYTES = 4 * 1024 * 1024
MAX_PUBLICATION_BYTES = 4 * 1024 * 1024
MAX_SKEW_NS = 24 * 3600 * 10**9  # a record more than a day away from the recorder's clock is forged or broken
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}(/[A-Za-z0-9_][A-Za-z0-9_.-]{0,31})?")  # sim/<robot>
_ID = re.compile(r"[A-Za-z0-9_.:-]{1,64}")
_decode = msgspec.json.Decoder(Exchange).decode
_decode_any = msgspec.json.Decoder().decode


class Refused(ValueError):
    """Why a record was not written (a short reason, no input echoed beyond a name)."""


def is_name(value: str) -> bool:
    """Whether `value` can name a process, service or method in a record."""
    return bool(_NAME.fullmatch(value))


def is_request_id(value: str) -> bool:
    """Whether `value` can be a record's request id."""
    return bool(_ID.fullmatch(value))


def _name(what: str, value: str) -> None:
    if not is_name(value):
        raise Refused(f"{what} is not a name")


def exchange(key: str, data: bytes, recv_ns: int) -> Exchange:
    """The record `data` received on `key`, if it is a well-formed Exchange of the process the key names."""
    if len(data) > MAX_RECORD_BYTES:
        raise Refused(f"record of {len(data)} bytes (limit {MAX_RECORD_BYTES})")
    try:
        rec = _decode(data)
    except msgspec.DecodeError as exc:
        raise Refused(f"not an Exchange: {str(exc)[:120]}") from None
    for what, value in (("caller", rec.caller), ("callee", rec.callee), ("method", rec.method), ("process", rec.process)):
        _name(what, value)
    if not _ID.fullmatch(rec.id):
        raise Refused("id is not a request id")
    if key != f"{RECORD_PREFIX}/{rec.process}":
        raise Refused(f"process {rec.process} sent on {key[:100]}")
    if rec.side == "callee" and rec.callee != rec.process:
        raise Refused(f"{rec.process} sent a record of serving as {rec.callee}")
    if rec.key != method_key(rec.callee, rec.method):
        raise Refused("key is not srs/v1/<callee>/<method>")
    if rec.seq < 1 or rec.seq >= 2**62:
        raise Refused("seq out of range")
    if not (abs(rec.request_ns - recv_ns) <= MAX_SKEW_NS and rec.request_ns <= rec.reply_ns <= rec.request_ns + MAX_SKEW_NS):
        raise Refused("request/reply times out of range")
    for what, ms in (("latency_ms", rec.latency_ms), ("server_ms", rec.server_ms)):
        if ms is not None and not (math.isfinite(ms) and 0 <= ms <= MAX_SKEW_NS / 1e6):
            raise Refused(f"{what} out of range")
    return rec


def publication(data: bytes) -> None:
    """Refuse a publication that is too big or not JSON (its channel says JSON)."""
    if len(data) > MAX_PUBLICATION_BYTES:
        raise Refused(f"publication of {len(data)} bytes (limit {MAX_PUBLICATION_BYTES})")
    try:
        _decode_any(data)
    except msgspec.DecodeError:
        raise Refused("publication is not JSON") from None


def log_time(attached: int | None, recv_ns: int) -> int:
    """The log time of a publication: the one it carries (the simulator's timeline) if within a day of its arrival,
    else its arrival time."""
    return attached if attached is not None and abs(attached - recv_ns) <= MAX_SKEW_NS else recv_ns
