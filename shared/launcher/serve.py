"""Run one service in this process until SIGTERM or Ctrl-C: what `srs serve NAME` and the launcher run.

The signal handler takes no lock (it writes one byte to a pipe the main thread reads; while the service
is still starting it exits at once), and the close is bounded by a watchdog. A child of the launcher
(SRS_PARENT_PID) whose launcher dies leaves at once, without a close: the launcher held the router, so a close
would talk to nobody, and every service keeps what it acknowledged through a SIGKILL (the recorder's chunks and
ledger, the KB's store, the coordinator's journal). The kernel's SIGTERM (PR_SET_PDEATHSIG) or the parent watch,
whichever comes first (the handler waits while the main thread is in a native call), ends it with os._exit: no
lock, no flush, nothing that can block, whatever the load.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from pathlib import Path

from shared.launcher.logbounds import bounded_logging
from shared.launcher.registry import ENV_PARENT_PID, ServiceSpec
from shared.orphans import watch_parent
from shared.secure.profile import ENV_IDENTITY
from shared.service import ServiceContext, ServiceGroup, open_fleet_service, open_service
from shared.zenoh_cli import ZenohOptions

CLOSE_GRACE_S = 4.0  # a clean close, within the launcher's 5 s before it kills


def serve(spec: ServiceSpec, zenoh: ZenohOptions, options: dict[str, str], data_root: Path, connect_timeout_ms: int,
          instance: str | None = None, robot: str | None = None, robot_services: tuple[str, ...] = (),
          robots: tuple[str, ...] = ()) -> None:
    """Open the service (for one robot, or for several `robots` in one process), hold it until a stop signal,
    close it cleanly."""
    bounded_logging(f"%(asctime)s {spec.name} %(levelname)s %(message)s")
    os.environ.setdefault(ENV_IDENTITY, spec.name)  # the secure profile's certificate: the service's own
    wake_r, wake_w = os.pipe()
    started = False

    parent = int(os.environ.get(ENV_PARENT_PID, "0"))

    def on_signal(signum: int, _frame: object) -> None:
        if parent and os.getppid() != parent:
            _orphaned()
        if not started:
            os._exit(128 + signum)  # nothing to close yet
        os.write(wake_w, b"x")

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, on_signal)
    if parent:
        watch_parent(parent, _orphaned)
    ctx: ServiceContext | ServiceGroup
    if robots:
        ctx = open_fleet_service(spec.name, spec.load(), robots, zenoh.connect, {**spec.options, **options}, data_root,
                                 connect_timeout_ms, zenoh.config_file, instance, robot_services)
    else:
        ctx = open_service(spec.name, spec.load(), zenoh.connect, {**spec.options, **options}, data_root, connect_timeout_ms,
                           zenoh.config_file, instance, robot, robot_services)
    started = True
    logging.getLogger(spec.name).info("instance %s serving on %s (state in %s)", ctx.instance, zenoh.connect, ctx.data_dir)
    try:
        os.read(wake_r, 1)
    finally:
        watchdog = threading.Timer(CLOSE_GRACE_S, os._exit, args=(1,))
        watchdog.daemon = True
        watchdog.start()
        ctx.close()


def _orphaned() -> None:
    """The launcher died: leave now (see the module docstring); one line to stderr, the service's log."""
    os.write(2, f"{time.strftime('%Y-%m-%d %H:%M:%S')} pid {os.getpid()}: the launcher is gone; leaving at once\n".encode())
    os._exit(1)
