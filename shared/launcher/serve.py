"""Run one service in this process until SIGTERM or Ctrl-C: what `srs serve NAME` and the launcher run.

The signal handler takes no lock (it writes one byte to a pipe the main thread reads; while the service
is still starting it exits at once), and the close is bounded by a watchdog. A child of the launcher
(SRS_PARENT_PID) also watches its parent: when the launcher dies, the child is out within 2 s.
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
ORPHAN_GRACE_S = 1.5  # the launcher is gone: nobody waits for a clean close


def serve(spec: ServiceSpec, zenoh: ZenohOptions, options: dict[str, str], data_root: Path, connect_timeout_ms: int,
          instance: str | None = None, robot: str | None = None, robot_services: tuple[str, ...] = (),
          robots: tuple[str, ...] = ()) -> None:
    """Open the service (for one robot, or for several `robots` in one process), hold it until a stop signal,
    close it cleanly."""
    bounded_logging(f"%(asctime)s {spec.name} %(levelname)s %(message)s")
    os.environ.setdefault(ENV_IDENTITY, spec.name)  # the secure profile's certificate: the service's own
    wake_r, wake_w = os.pipe()
    started = False

    def on_signal(signum: int, _frame: object) -> None:
        if not started:
            os._exit(128 + signum)  # nothing to close yet
        os.write(wake_w, b"x")

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, on_signal)
    parent = int(os.environ.get(ENV_PARENT_PID, "0"))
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
        orphan = bool(parent) and os.getppid() != parent
        watchdog = threading.Timer(ORPHAN_GRACE_S if orphan else CLOSE_GRACE_S, os._exit, args=(1,))
        watchdog.daemon = True
        watchdog.start()
        ctx.close()


def _orphaned() -> None:
    """The launcher died: stop this service as SIGTERM would (its close bounded by ORPHAN_GRACE_S)."""
    os.kill(os.getpid(), signal.SIGTERM)
    # The handler runs only when the main thread gets back to Python; blocked in a native call (a session
    # still opening toward the dead launcher's router) it never does, so leave without it.
    time.sleep(ORPHAN_GRACE_S)
    os._exit(1)
