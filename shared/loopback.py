"""A minimal echo service with a raw-Zenoh twin, for the backbone benchmarks: the same bytes answered
once through the typed RPC layer and once by a bare queryable replying in its callback."""

from __future__ import annotations

import msgspec

from shared.service import ServiceContext

RAW_KEY = "srs-bench/raw/echo"


class Echo(msgspec.Struct, forbid_unknown_fields=True):
    """A small payload with a counter, enough to check that replies are not mixed up."""

    text: str
    n: int = 0


def echo(r: Echo) -> Echo:
    """The reply is the request with n + 1."""
    return Echo(r.text, r.n + 1)


def build(ctx: ServiceContext) -> None:
    """Typed `echo` on srs/v1/<name>/echo and the raw twin on srs-bench/raw/echo."""
    ctx.server.add("echo", Echo, Echo, echo)
    raw = ctx.session.declare_queryable(RAW_KEY, lambda q: q.reply(RAW_KEY, q.payload.to_bytes() if q.payload else b""), complete=True)
    ctx.on_close(raw.undeclare)
