"""A small service for the backbone's own tests: echo, typed errors, a crash and a slow method."""

from __future__ import annotations

import os
import time

import msgspec

from shared.errors import DomainError
from shared.loopback import Echo, echo
from shared.service import ServiceContext


class Sleep(msgspec.Struct, forbid_unknown_fields=True):
    seconds: float


class Tick(msgspec.Struct, forbid_unknown_fields=True):
    count: int


def build(ctx: ServiceContext) -> None:
    """echo returns its input with n+1; missing raises a not_found domain error; crash raises; sleep blocks (nap too, but is
    not declared idempotent); pid tells who serves."""
    ctx.server.add("echo", Echo, Echo, echo, idempotent=True)
    ctx.declare_topic("ticks", Tick)

    def missing(r: Echo) -> Echo:
        raise DomainError(f"no such thing: {r.text}", "not_found")

    def crash(r: Echo) -> Echo:
        raise ValueError("boom")

    def sleep(r: Sleep) -> Sleep:
        time.sleep(r.seconds)
        return r

    def tick(r: Tick) -> Tick:
        ctx.publish("ticks", r)
        return r

    ctx.server.add("missing", Echo, Echo, missing)
    ctx.server.add("crash", Echo, Echo, crash)
    ctx.server.add("sleep", Sleep, Sleep, sleep, idempotent=True)
    ctx.server.add("nap", Sleep, Sleep, sleep)
    ctx.server.add("tick", Tick, Tick, tick)
    ctx.server.add("pid", Echo, Echo, lambda r: Echo(str(os.getpid())))
