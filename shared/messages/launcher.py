"""What the launcher tells `srs status`: each supervised process."""

from __future__ import annotations

from typing import Literal

import msgspec


class StatusRequest(msgspec.Struct, forbid_unknown_fields=True):
    """Ask the launcher for its processes."""


class ProcessStatus(msgspec.Struct, forbid_unknown_fields=True):
    """One supervised service process."""

    name: str
    pid: int | None
    state: Literal["starting", "running", "backoff", "stopped"]
    uptime_s: float
    restarts: int
    last_exit: int | None = None


class LauncherStatus(msgspec.Struct, forbid_unknown_fields=True):
    """The launcher's view: router endpoint and every process."""

    endpoint: str
    pid: int
    processes: list[ProcessStatus]
