"""Run one service in this process until SIGTERM or Ctrl-C: what `srs serve NAME` and the launcher run."""

from __future__ import annotations

import logging
import os
import signal
import threading
from pathlib import Path

from shared.launcher.registry import ServiceSpec
from shared.secure.profile import ENV_IDENTITY
from shared.service import open_service
from shared.zenoh_cli import ZenohOptions


def serve(spec: ServiceSpec, zenoh: ZenohOptions, options: dict[str, str], data_root: Path, connect_timeout_ms: int,
          instance: str | None = None) -> None:
    """Open the service, hold it until a stop signal, close it cleanly."""
    logging.basicConfig(level=logging.INFO, format=f"%(asctime)s {spec.name} %(levelname)s %(message)s")
    os.environ.setdefault(ENV_IDENTITY, spec.name)  # the secure profile's certificate: the service's own
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    ctx = open_service(spec.name, spec.load(), zenoh.connect, {**spec.options, **options}, data_root, connect_timeout_ms,
                       zenoh.config_file, instance)
    logging.getLogger(spec.name).info("instance %s serving on %s (state in %s)", ctx.instance, zenoh.connect, ctx.data_dir)
    try:
        stop.wait()
    finally:
        ctx.close()
