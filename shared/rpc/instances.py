"""Which instances (replicas) of a service are alive, and which one a caller should ask next.

Each instance holds a liveliness token @srs/v1/instance/<service>/<instance>; a liveliness subscriber
per service (declared at the first call, with history) keeps the live set current without polling.
The pick is the live instance with the fewest calls in flight from this process, ties broken in turn,
so concurrent callers spread over the replicas; an instance that just failed to answer is skipped for
a moment, so the retry of an idempotent call goes to another one even before its token is gone.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import zenoh

from shared.keys import INSTANCE_PREFIX
from shared.secure.profile import secure_dir

SUSPECT_S = 2.0  # how long an instance that gave no answer is passed over


class Instances:
    """The live instances of the services this process calls, and its calls in flight to each."""

    def __init__(self, session: zenoh.Session) -> None:
        self.session = session
        self._lock = threading.Lock()
        self._declare_lock = threading.Lock()
        self._live: dict[str, set[str]] = {}
        self._subscribers: dict[str, zenoh.Subscriber] = {}
        self._in_flight: dict[tuple[str, str], int] = {}
        self._suspect: dict[tuple[str, str], float] = {}
        self._turn = itertools.count()
        self._shared_only = secure_dir() is not None

    def _watch(self, service: str) -> None:
        """Subscribe to the tokens of `service`'s instances the first time it is called (never under _lock,
        since a history sample may arrive on this very thread)."""
        with self._declare_lock:
            if service in self._subscribers:
                return
            prefix = f"{INSTANCE_PREFIX}/{service}/"
            self._subscribers[service] = self.session.liveliness().declare_subscriber(
                f"{prefix}*", lambda s: self._on_token(service, str(s.key_expr)[len(prefix):], s.kind), history=True)

    def _on_token(self, service: str, instance: str, kind: zenoh.SampleKind) -> None:
        """Liveliness callback: only updates the set (never blocks)."""
        with self._lock:
            live = self._live.setdefault(service, set())
            if kind == zenoh.SampleKind.PUT:
                live.add(instance)
                self._suspect.pop((service, instance), None)
            else:
                live.discard(instance)

    def live(self, service: str) -> set[str]:
        """The instances of `service` whose tokens are declared now (empty until the first history arrives)."""
        self._watch(service)
        with self._lock:
            return set(self._live.get(service, ()))

    def _pick(self, service: str) -> str | None:
        """The live instance with the fewest calls in flight, taking turns on ties (under _lock)."""
        now = time.monotonic()
        live = self._live.get(service, set())
        fresh = [i for i in live if self._suspect.get((service, i), 0.0) <= now]
        candidates = sorted(fresh or live)
        if not candidates:
            return None
        turn = next(self._turn)
        return min(candidates, key=lambda i: (self._in_flight.get((service, i), 0),
                                              (candidates.index(i) - turn) % len(candidates)))

    def in_flight(self, service: str) -> dict[str, int]:
        """Calls this process has in flight to each live instance of `service` (what the pick balances)."""
        with self._lock:
            return {i: self._in_flight.get((service, i), 0) for i in sorted(self._live.get(service, ()))}

    @contextmanager
    def calling(self, service: str, given: str | None = None) -> Iterator[str | None]:
        """Pick the instance for one call (or take the `given` one) and count the call in flight to it for as long
        as it lasts; None when no instance is known yet (then the caller uses the shared key and Zenoh chooses). Always None under
        the secure profile: an instance key's verbatim @chunk matches no access-control wildcard, so the router
        would drop the call (README, Security)."""
        if self._shared_only:
            yield None
            return
        self._watch(service)
        with self._lock:
            instance = given or self._pick(service)
            if instance is None:
                key = None
            else:
                key = (service, instance)
                self._in_flight[key] = self._in_flight.get(key, 0) + 1
        try:
            yield instance
        finally:
            if key is not None:
                with self._lock:
                    self._in_flight[key] -= 1

    def suspect(self, service: str, instance: str) -> None:
        """`instance` gave no answer (gone or stuck): pass it over for SUSPECT_S unless its token comes back."""
        with self._lock:
            self._suspect[(service, instance)] = time.monotonic() + SUSPECT_S

    def close(self) -> None:
        """Undeclare the liveliness subscribers."""
        with self._declare_lock:
            subscribers, self._subscribers = list(self._subscribers.values()), {}
        with self._lock:
            self._live.clear()
        for s in subscribers:
            s.undeclare()
