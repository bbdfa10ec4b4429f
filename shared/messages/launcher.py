"""What the launcher tells `srs status`: each supervised process."""

from __future__ import annotations

from typing import Literal

import msgspec


class StatusRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True):
    """Ask the launcher for its processes."""


class ProcessStatus(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, kw_only=True):
    """One supervised service process."""

    name: str
    pid: int | None = None
    state: Literal["starting", "running", "backoff", "stopped"]
    uptime_s: float
    restarts: int
    last_exit: int | None = None
    serves: list[str] = []
    """The services it is, when one process serves several robots (sim/r1, sim/r2 of `srs up --robots`)."""


class LauncherStatus(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True):
    """The launcher's view: router endpoint and every process."""

    endpoint: str
    pid: int
    processes: list[ProcessStatus]
