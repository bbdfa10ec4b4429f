"""What is wrong with a log file, said before reading it: empty, not MCAP at all, or cut short (a recorder killed
mid-write, or still writing), each as a BadLog whose message says what to do."""

from __future__ import annotations

import contextlib
import struct
from collections.abc import Iterator
from pathlib import Path

from mcap.exceptions import McapError

from shared.errors import DomainError

MAGIC = b"\x89MCAP0\r\n"
"""Every MCAP file starts and ends with these bytes."""


class BadLog(DomainError):
    """A file that cannot be read as a recorded log."""


def recover_hint(path: Path) -> str:
    """The command that turns a cut-short log into a readable copy."""
    return f"`srs log recover {path}` makes a readable copy"


def check_mcap_start(path: Path) -> None:
    """BadLog unless `path` starts like an MCAP file (what `srs log recover` needs)."""
    with open(path, "rb") as f:
        head = f.read(len(MAGIC))
    if not head:
        raise BadLog(f"{path} is empty: not an MCAP log")
    if head != MAGIC:
        raise BadLog(f"{path} is not an MCAP file (it does not start with the MCAP magic bytes)")


def check_log(path: Path) -> None:
    """BadLog unless `path` is a complete MCAP file, with a message for each way it is not."""
    check_mcap_start(path)
    with open(path, "rb") as f:
        f.seek(0, 2)
        size = f.tell()
        f.seek(max(0, size - len(MAGIC)))
        tail = f.read()
    if size < 2 * len(MAGIC) or tail != MAGIC:
        raise BadLog(f"{path} is cut short (no MCAP footer: the recorder was killed, or is still writing it); "
                     + recover_hint(path))


@contextlib.contextmanager
def reading(path: Path) -> Iterator[None]:
    """Turn a failure inside a complete-looking file (a corrupt chunk or record) into a BadLog."""
    try:
        yield
    except (McapError, struct.error, EOFError, ValueError) as exc:
        if isinstance(exc, DomainError):
            raise
        raise BadLog(f"{path} is corrupt ({type(exc).__name__}: {exc}); {recover_hint(path)}") from None
