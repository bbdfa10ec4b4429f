"""What a recorder has accounted for of each process's numbered records (on disk, or counted lost), saved beside
the log after every flush. A restarted recorder reads its predecessor's: the records that one received but never
wrote, and those sent to it as it died, are then counted as lost (they would otherwise vanish uncounted, the new
recorder taking a process's first record it sees for where it joined)."""

from __future__ import annotations

import logging
import os
from collections.abc import Iterable
from pathlib import Path

import msgspec

log = logging.getLogger(__name__)


def durable_ns(path: Path) -> int:
    """The time a ledger at `path` says every record received before was on disk (0: no such ledger, or not known)."""
    try:
        return msgspec.json.decode(path.read_bytes(), type=_Saved).durable_ns
    except (OSError, msgspec.DecodeError):
        return 0


class _Saved(msgspec.Struct, forbid_unknown_fields=True):
    """The file: per process, [highest seq seen, seqs accounted for] of its current run; and the time (ns since the
    epoch) before which every record the recorder received was on disk (0: not known), so a loss can be dated."""

    processes: dict[str, tuple[int, int]]
    durable_ns: int = 0


def ledger_path(log_file: Path) -> Path:
    """Where the ledger of the log begun in `log_file` (and continued in its -2, -3, ... files) is kept."""
    return log_file.with_name(log_file.name + ".seqs")


class Ledger:
    """Per process: the highest `seq` seen and how many of its seqs are accounted for (written, or lost)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.top: dict[str, int] = {}
        self.accounted: dict[str, int] = {}
        self.before: dict[str, tuple[int, int]] = {}
        """The predecessor's (top, accounted) of the processes not heard from yet."""
        if path.exists():
            try:
                self.before = dict(msgspec.json.decode(path.read_bytes(), type=_Saved).processes)
            except (OSError, msgspec.DecodeError) as exc:
                log.warning("recorder: %s unreadable (%s): losses before this recorder go uncounted", path, exc)

    def joined(self, process: str, seq: int) -> int:
        """The first record of `process` this recorder sees: how many of its records the predecessor lost (every
        seq below this one it did not account for; all of them if the process restarted meanwhile)."""
        prev = self.before.pop(process, None)
        self.restarted(process, seq)
        if prev is None:
            return 0
        top, done = prev
        return seq - 1 - done if seq > top else (top - done) + (seq - 1)

    def restarted(self, process: str, seq: int) -> None:
        """`process` numbers from 1 again (or was joined at `seq`): everything below is accounted for."""
        self.top[process], self.accounted[process] = seq, seq - 1

    def arrived(self, process: str, seq: int, missing: int) -> None:
        """Record `seq` of `process` arrived, `missing` of its records before it never did (counted lost)."""
        self.top[process] = max(self.top.get(process, 0), seq)
        self.accounted[process] = self.accounted.get(process, 0) + missing

    def written(self, owners: Iterable[str]) -> None:
        """Records of these processes (one entry per record) reached the disk."""
        for process in owners:
            self.accounted[process] = self.accounted.get(process, 0) + 1

    def save(self, durable_ns: int = 0) -> None:
        """Replace the file (written aside, then renamed: never half a ledger); the predecessor's entries of the
        processes not heard from again are kept. `durable_ns`: what was received before then is on disk."""
        data = msgspec.json.encode(_Saved({**self.before, **{p: (t, self.accounted.get(p, 0)) for p, t in self.top.items()}},
                                          durable_ns))
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            tmp.write_bytes(data)
            os.replace(tmp, self.path)
        except OSError as exc:
            log.warning("recorder: cannot save %s: %s", self.path, exc)
