"""Joins the caller's and the callee's records of one call (same request id) into one, keeping both
ends' timing: the caller's request/reply times and latency, the callee's start time (`served_ns`) and
handling time (`server_ms`). A record whose other half has not come within `window_s` is written alone
(a callee of an older version, a half lost on the way). A record that says its other end does not record
(`paired` false: a caller with no recorder, a callee without one) is written at once."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import msgspec

from shared.messages.record import Exchange

PAIR_WINDOW_S = 0.4
Item = tuple[str, str, bytes, int]  # kind, key, data, received (ns)
_encode = msgspec.json.Encoder().encode


def merged(caller: Exchange, callee: Exchange) -> Exchange:
    """The caller's record with the callee's times added."""
    return msgspec.structs.replace(caller, side="both", served_ns=callee.request_ns, server_ms=callee.latency_ms,
                                   instance=caller.instance or callee.instance)


class Pairing:
    """Holds each exchange record until its other half comes or its window passes."""

    def __init__(self, window_s: float = PAIR_WINDOW_S, clock: Callable[[], float] = time.monotonic) -> None:
        self.window_s = window_s
        self.joined = 0
        self._clock = clock
        self._pending: dict[str, tuple[Exchange, Item, float]] = {}

    def arrive(self, rec: Exchange, item: Item) -> Iterator[Item]:
        """What can be written now that `rec` (the checked form of `item`) came: the joined record, or nothing."""
        other = self._pending.pop(rec.id, None)
        if other is not None and {other[0].side, rec.side} == {"caller", "callee"}:
            caller, callee = (other[0], rec) if rec.side == "callee" else (rec, other[0])
            base = other[1] if rec.side == "callee" else item
            self.joined += 1
            yield base[0], base[1], _encode(merged(caller, callee)), base[3]
            return
        if other is not None:  # the same id twice from one side: no pair to wait for
            yield other[1]
        if rec.paired:
            self._pending[rec.id] = (rec, item, self._clock())
        else:  # nobody else records this call: write it now
            yield item

    def due(self, everything: bool = False) -> Iterator[Item]:
        """The records whose window has passed (all of them with `everything`), oldest first."""
        now = self._clock()
        while self._pending:
            rid, (_, item, since) = next(iter(self._pending.items()))
            if not everything and now - since < self.window_s:
                return
            del self._pending[rid]
            yield item

    def oldest_ns(self) -> int | None:
        """When the oldest record still waiting for its other half was received (ns since the epoch), or None."""
        for _, item, _ in self._pending.values():
            return item[3]
        return None

    def __len__(self) -> int:
        return len(self._pending)
