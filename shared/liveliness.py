"""Who is alive: the services whose liveliness tokens (@srs/v1/alive/<service>) are declared now. A robot's own
services carry its name as a second chunk (`sim/r1`: @srs/v1/alive/sim/r1)."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator

import zenoh

from shared.keys import ALIVE_PREFIX, INSTANCE_PREFIX
from shared.zconfig import open_client


def alive_services(session: zenoh.Session) -> set[str]:
    """Names of the services whose liveliness tokens are declared now."""
    return {_service(str(r.ok.key_expr)) for r in session.liveliness().get(f"{ALIVE_PREFIX}/**", timeout=1.0) if r.ok}


def _service(alive_key: str) -> str:
    """The service an alive token names: the key after @srs/v1/alive/."""
    return alive_key[len(ALIVE_PREFIX) + 1:]


def alive_instances(session: zenoh.Session) -> set[tuple[str, str]]:
    """(service, instance) of every instance whose token (@srs/v1/instance/<service>/<instance>) is declared now."""
    found = set()
    for r in session.liveliness().get(f"{INSTANCE_PREFIX}/**", timeout=1.0):
        if r.ok:
            service, _, instance = str(r.ok.key_expr)[len(INSTANCE_PREFIX) + 1:].rpartition("/")
            found.add((service, instance))
    return found


def wait_alive(endpoint: str, name: str, timeout: float, session: zenoh.Session | None = None, present: bool = True) -> None:
    """Wait until service `name` is alive (or, with present=False, gone); TimeoutError otherwise."""
    with contextlib.ExitStack() as stack:
        s = session or stack.enter_context(contextlib.closing(open_client(endpoint)))
        deadline = time.monotonic() + timeout
        while (name in alive_services(s)) != present:
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {name!r} {'not alive' if present else 'still alive'} after {timeout:.3g} s")
            time.sleep(0.05)


def missing_after(session: zenoh.Session, names: list[str], timeout: float) -> list[str]:
    """Wait up to `timeout` seconds until every one of `names` is alive; those still missing then, in order."""
    deadline = time.monotonic() + timeout
    while True:
        alive = alive_services(session)
        missing = [n for n in names if n not in alive]
        if not missing or time.monotonic() >= deadline:
            return missing
        time.sleep(0.1)


class AliveWatch:
    """A live view of which services hold their liveliness tokens, kept by one liveliness subscriber.

    The Zenoh callback only updates a set under a condition (no waiting in it); `wait` blocks the caller."""

    def __init__(self, session: zenoh.Session) -> None:
        self._alive: set[str] = set()
        self._departures: dict[str, int] = {}
        self._listeners: dict[str, list[Callable[[], None]]] = {}
        self._changed = threading.Condition()
        self._sub = session.liveliness().declare_subscriber(f"{ALIVE_PREFIX}/**", self._on_sample, history=True)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        name = _service(str(sample.key_expr))
        with self._changed:
            if sample.kind == zenoh.SampleKind.PUT:
                self._alive.add(name)
            else:
                self._alive.discard(name)
                self._departures[name] = self._departures.get(name, 0) + 1
            self._changed.notify_all()
            told = list(self._listeners.get(name, ())) if sample.kind == zenoh.SampleKind.DELETE else []
        for fn in told:
            fn()

    @contextlib.contextmanager
    def departures_told(self, name: str, fn: Callable[[], None]) -> Iterator[None]:
        """Within the block, call `fn` when `name`'s token goes (in the Zenoh callback: `fn` must not block)."""
        with self._changed:
            self._listeners.setdefault(name, []).append(fn)
        try:
            yield
        finally:
            with self._changed:
                self._listeners[name].remove(fn)

    def is_alive(self, name: str) -> bool:
        """Whether `name` holds its token now, as far as this session has heard."""
        with self._changed:
            return name in self._alive

    def departures(self, name: str) -> int:
        """How often `name`'s token has gone since this watch began (a restart, or a lost connection)."""
        with self._changed:
            return self._departures.get(name, 0)

    def wait(self, name: str, timeout: float) -> bool:
        """Wait up to `timeout` seconds until `name` holds its token; whether it does."""
        with self._changed:
            return self._changed.wait_for(lambda: name in self._alive, timeout)

    def close(self) -> None:
        """Stop watching."""
        self._sub.undeclare()
