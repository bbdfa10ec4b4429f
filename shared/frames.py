"""Length-prefixed msgpack frames over a pipe: how a service talks to a child process of its own (the KB's SPARQL
process, the planner's solve processes)."""

from __future__ import annotations

import struct
from typing import IO, Any

import msgspec

_HEADER = struct.Struct("<I")


def write_frame(stream: IO[bytes], payload: object) -> None:
    """Send one msgpack-encoded value."""
    data = msgspec.msgpack.encode(payload)
    stream.write(_HEADER.pack(len(data)) + data)
    stream.flush()


def read_frame(stream: IO[bytes]) -> Any:
    """Receive one value; EOFError when the other side is gone."""
    header = _read_exactly(stream, _HEADER.size)
    if len(header) < _HEADER.size:
        raise EOFError("the other side closed the pipe")
    (size,) = _HEADER.unpack(header)
    data = _read_exactly(stream, size)
    if len(data) < size:
        raise EOFError("the other side closed the pipe mid-frame")
    return msgspec.msgpack.decode(data)


def _read_exactly(stream: IO[bytes], size: int) -> bytes:
    """`size` bytes, or fewer only at end of stream: an unbuffered pipe returns what it holds (64 KB at most)."""
    parts: list[bytes] = []
    left = size
    while left > 0 and (part := stream.read(left)):
        parts.append(part)
        left -= len(part)
    return b"".join(parts)
