"""The live system the experiments run against: the whole set started here (the launcher's supervisor, router
included, recording to a log of its own), or a running one reached through its router."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from zenoh import Session

from shared.launcher.registry import DEFAULT_REGISTRY, RECORDER, load_registry
from shared.launcher.supervisor import Supervisor
from shared.liveliness import missing_after
from shared.messages.backbone import Health, HealthRequest
from shared.rpc import Client, RpcError
from shared.zenoh_cli import ZenohOptions


@dataclass(frozen=True)
class LiveSystem:
    """A session on the system's router, and the MCAP log its recorder writes."""

    session: Session
    log: Path


def log_of(session: Session) -> Path:
    """The file the running recorder writes, from its health report."""
    try:
        health = Client(session, "demo").call(RECORDER, "_health", HealthRequest(), Health, timeout=5.0)
    except RpcError as exc:
        raise TimeoutError(f"the recorder did not say where it logs: {exc.message}") from exc
    return Path(health.extra["file"])


@contextlib.contextmanager
def own_system(zenoh: ZenohOptions, data_root: Path, log: Path, ready_timeout: float) -> Iterator[LiveSystem]:
    """Start the router and every service of the registry, recording to `log`; stop them all on exit. TimeoutError
    if some service is not up in time."""
    sup = Supervisor(load_registry(DEFAULT_REGISTRY), zenoh, data_root, DEFAULT_REGISTRY, {RECORDER: {"log": str(log)}})
    sup.start()
    try:
        missing = sup.wait_ready(ready_timeout)
        if missing:
            raise TimeoutError(f"not ready after {ready_timeout:.0f} s: {', '.join(missing)} (see {data_root / 'logs'})")
        assert sup.session is not None
        yield LiveSystem(sup.session, log)
    finally:
        sup.stop()


@contextlib.contextmanager
def connected_system(zenoh: ZenohOptions, ready_timeout: float) -> Iterator[LiveSystem]:
    """Reach a running system and wait until every service of the registry holds its liveliness token (TimeoutError
    otherwise)."""
    session = zenoh.open_client()
    try:
        missing = missing_after(session, [spec.name for spec in load_registry(DEFAULT_REGISTRY)], ready_timeout)
        if missing:
            raise TimeoutError(f"not alive after {ready_timeout:.0f} s behind {zenoh.connect}: {', '.join(missing)}")
        yield LiveSystem(session, log_of(session))
    finally:
        session.close()
