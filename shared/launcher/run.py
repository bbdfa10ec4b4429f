"""The body of `srs up`: start, wait until ready, show status, stay up until Ctrl-C or SIGTERM."""

from __future__ import annotations

import logging
import signal
import threading
from pathlib import Path

from shared.launcher.deployment import for_role, parse_replicas, parse_robots
from shared.launcher.registry import RECORDER, load_registry
from shared.launcher.roles import Role
from shared.launcher.status import collect, render
from shared.launcher.supervisor import Supervisor
from shared.zenoh_cli import ZenohOptions

log = logging.getLogger("srs.launcher")


def run_up(zenoh: ZenohOptions, registry: Path, data_root: Path, log_file: str | None, ready_timeout: float,
           once: bool = False, role: Role = "all", replicas: str = "", robot: str | None = None, robots: str = "") -> int:
    """Run the set of `role` (every service, or one host's) with `replicas`; with `once`, stop as soon as it is
    ready (a health check). Returns an exit code."""
    data_root.mkdir(parents=True, exist_ok=True)
    (data_root / "logs").mkdir(exist_ok=True)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s launcher %(levelname)s %(message)s",
                        handlers=[logging.StreamHandler(), logging.FileHandler(data_root / "logs" / "launcher.log")])
    specs = for_role(load_registry(registry), role)
    counts = parse_replicas(replicas, specs)
    fleet = parse_robots(robots) if robots else ()
    extra = {RECORDER: {"log": log_file}} if log_file else {}
    sup = Supervisor(specs, zenoh, data_root, registry, extra, counts, robot, fleet)
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    sup.start()
    try:
        missing = sup.wait_ready(ready_timeout)
        if missing:
            log.error("not ready after %.0f s: %s (see %s)", ready_timeout, ", ".join(missing), data_root / "logs")
            return 1
        render(collect(zenoh, session=sup.session, expected=[n for c in sup.children for n in c.instance.services]))
        log.info("all %d processes alive on %s%s; Ctrl-C stops them", len(sup.children), zenoh.listen,
                 f" (peer routers {', '.join(zenoh.peers)})" if zenoh.peers else "")
        if not once:
            stop.wait()
        return 0
    finally:
        sup.stop()
        log.info("stopped")
