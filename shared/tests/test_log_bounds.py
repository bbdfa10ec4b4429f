"""Service logs stay bounded: a huge message is cut to one short line, and the launcher rotates a child's log
(keeping a few older files) while the child goes on appending to it."""

from __future__ import annotations

import logging
import time

from shared.launcher.logbounds import MAX_LINE, BoundedFormatter
from shared.launcher.registry import load_registry
from shared.launcher.supervisor import Supervisor
from shared.testing import free_port
from shared.tests.conftest import ECHO_REGISTRY
from shared.zenoh_cli import ZenohOptions


def test_a_huge_message_and_its_traceback_are_cut_to_one_bounded_line() -> None:
    fmt = BoundedFormatter("%(levelname)s %(message)s")
    try:
        raise ValueError("x" * 10_000_000)
    except ValueError as exc:
        record = logging.LogRecord("t", logging.ERROR, __file__, 1, "failed on %s", ("y" * 5_000_000,), (type(exc), exc, exc.__traceback__))
    line = fmt.format(record)
    assert len(line) < MAX_LINE + 100 and "characters, cut" in line


def test_the_launcher_rotates_a_growing_child_log_and_keeps_three(tmp_path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    sup = Supervisor([s for s in load_registry(ECHO_REGISTRY) if s.name == "echo"], ZenohOptions(listen=endpoint, connect=endpoint),
                     tmp_path, ECHO_REGISTRY)
    sup.max_log_bytes = 50_000
    sup.start()
    try:
        log = tmp_path / "logs" / "echo.log"
        for _ in range(5):  # what a chatty child appends, five times over the limit
            with open(log, "ab") as f:
                f.write(b"z" * 60_000 + b"\n")
            deadline = time.monotonic() + 10
            while log.stat().st_size > 50_000 and time.monotonic() < deadline:
                time.sleep(0.1)
        assert log.stat().st_size <= 50_000
        assert sorted(p.name for p in log.parent.glob("echo.log.*")) == ["echo.log.1", "echo.log.2", "echo.log.3"]
        assert all(p.stat().st_size > 50_000 for p in log.parent.glob("echo.log.*"))
    finally:
        sup.stop()
