"""Server side of the typed RPC: each method is a complete queryable on srs/v1/<service>/<method>.

Every replica of a service declares that same key (Zenoh routes an unaddressed get to one of them),
and, given an instance id, also srs/v1/<service>/@<instance>/<method>, so callers can spread their
calls over the replicas they see alive (shared/rpc/instances.py).

The Zenoh callback only enqueues the query; a pool of worker threads decodes, runs the handler and
replies, so a slow handler never blocks Zenoh. A caller says how long it waits (its attachment): a call it has given
up is dropped unserved, and leaves its place in a full queue to a new one; a handler that waits asks `call_deadline`. Bad payloads get a `bad_request` naming the field; a DomainError
(shared/errors.py) raised by a handler is answered with its code and message.
"""

from __future__ import annotations

import collections
import functools
import logging
import threading
import time
import uuid
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import msgspec
import zenoh

from shared.errors import DomainError
from shared.keys import instance_method_key, method_key
from shared.messages.errors import ErrorReply
from shared.messages.record import Exchange
from shared.recording.emitter import ExchangeEmitter
from shared.recording.validate import is_name, is_request_id
from shared.rpc import meta

log = logging.getLogger(__name__)
_encode = msgspec.json.Encoder().encode
_json_check = msgspec.json.Decoder().decode
MAX_MESSAGE = 1000
DEFAULT_REQUEST_BYTES = 64 << 10  # what a method takes unless it says otherwise (published in its _schema)
MAX_REQUEST_BYTES = 1 << 20  # what the methods that carry a scene, a scenario or PDDL text take
MAX_MAGNITUDE = 1e6  # no real quantity of this domain (metres, seconds, megabytes, degrees) is larger


class BrokenReply(Exception):
    """A handler's reply that does not decode as its own type (a bug: answered `internal`)."""


def out_of_range(value: object, path: str = "") -> str | None:
    """Where (a JSON path suffix) the first NaN, infinity or real number beyond ±MAX_MAGNITUDE sits, or None
    (integers are counts, ids and seeds: msgspec already keeps them within 64 bits)."""
    if isinstance(value, float):
        return None if -MAX_MAGNITUDE <= value <= MAX_MAGNITUDE else path or "$"
    items: Iterable[tuple[Any, Any]]
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, list | tuple):
        items = enumerate(value)
    else:
        return None
    for key, item in items:
        if (found := out_of_range(item, f"{path}.{key}" if isinstance(key, str) else f"{path}[{key}]")) is not None:
            return found
    return None


@dataclass(frozen=True)
class Method:
    """One served method: its key, types and handler."""

    name: str
    key: str
    request_type: type
    reply_type: type
    handler: Callable[[Any], Any]
    decoder: msgspec.json.Decoder
    reply_decoder: msgspec.json.Decoder
    idempotent: bool
    lane: _Lane
    max_bytes: int


@dataclass(frozen=True)
class _Call:
    """A query waiting in a lane, with its caller's metadata and the time.monotonic() its caller gives up at (None:
    the caller did not say)."""

    method: Method
    query: zenoh.Query
    meta: meta.CallMeta | None
    deadline: float | None

    def given_up(self) -> bool:
        return self.deadline is not None and time.monotonic() >= self.deadline


_serving = threading.local()


def call_deadline() -> float | None:
    """When (time.monotonic()) the caller of the call this thread serves gives up, None if it did not say: a handler
    that waits (for a process, a lock) waits no longer than that."""
    return getattr(_serving, "deadline", None)


class _Lane:
    """A bounded queue and the worker threads that serve it. A call whose caller has given up is dropped unserved
    when a worker reaches it, or when a new call finds the queue full: its place goes to a call still awaited."""

    def __init__(self, server: Server, name: str, workers: int, backlog: int) -> None:
        self.name = name
        self.backlog = backlog
        self._calls: collections.deque[_Call] = collections.deque()
        self._changed = threading.Condition()
        self._closing = False
        self.workers = [threading.Thread(target=server._work, args=(self,), name=f"{server.service}-{name}-{i}",
                                         daemon=True) for i in range(workers)]
        for w in self.workers:
            w.start()

    def offer(self, call: _Call) -> bool:
        """Queue `call` without blocking; False if the queue is full of calls still awaited."""
        with self._changed:
            if len(self._calls) >= self.backlog:
                kept = [c for c in self._calls if not c.given_up()]
                for c in self._calls:
                    if c.given_up():
                        c.query.drop()
                self._calls = collections.deque(kept)
            if len(self._calls) >= self.backlog:
                return False
            self._calls.append(call)
            self._changed.notify()
            return True

    def take(self) -> _Call | None:
        """The next call still awaited (those given up are dropped); None once the lane closes and nothing is left."""
        with self._changed:
            while True:
                self._changed.wait_for(lambda: self._calls or self._closing)
                if not self._calls:
                    return None
                call = self._calls.popleft()
                if not call.given_up():
                    return call
                call.query.drop()

    def close(self) -> None:
        """Let the workers serve what is queued, then end them."""
        with self._changed:
            self._closing = True
            self._changed.notify_all()
        for w in self.workers:
            w.join(timeout=5)


class Server:
    """Serves the methods of one service from a worker pool (the `rpc` lane), or from a lane of their own, so that
    a slow kind of call (the KB's SPARQL) waits only for its own kind and is refused when its lane is full."""

    def __init__(self, session: zenoh.Session, service: str, workers: int = 4, backlog: int = 1024,
                 instance: str | None = None, emitter: ExchangeEmitter | None = None) -> None:
        self.session = session
        self.emitter = emitter
        self.service = service
        self.instance = instance
        self.methods: dict[str, Method] = {}
        self._queryables: list[zenoh.Queryable] = []
        self._lanes = {"rpc": _Lane(self, "rpc", workers, backlog)}

    def add_lane(self, name: str, workers: int, backlog: int) -> None:
        """A lane of `workers` threads and a queue of `backlog` calls, for the methods added with lane=name."""
        if name in self._lanes:
            raise ValueError(f"{self.service}: lane {name!r} declared twice")
        self._lanes[name] = _Lane(self, name, workers, backlog)

    def add(self, name: str, request_type: type, reply_type: type, handler: Callable[[Any], Any],
            idempotent: bool = False, lane: str = "rpc", max_bytes: int = DEFAULT_REQUEST_BYTES) -> None:
        """Serve `handler(request) -> reply` on srs/v1/<service>/<name>; `idempotent`: twice has the effect of once;
        a request over `max_bytes` is refused (bad_request) before it is decoded."""
        if name in self.methods:
            raise ValueError(f"{self.service}: method {name!r} declared twice")
        m = Method(name, method_key(self.service, name), request_type, reply_type, handler,
                   msgspec.json.Decoder(request_type), msgspec.json.Decoder(reply_type), idempotent, self._lanes[lane],
                   max_bytes)
        self.methods[name] = m
        keys = [m.key] + ([instance_method_key(self.service, self.instance, name)] if self.instance else [])
        for key in keys:
            self._queryables.append(self.session.declare_queryable(key, functools.partial(self._enqueue, m), complete=True))

    def _enqueue(self, m: Method, query: zenoh.Query) -> None:
        """Zenoh callback: never blocks; a full backlog is answered `unavailable` at once."""
        try:
            call = meta.call_meta_decoder.decode(query.attachment.to_bytes()) if query.attachment else None
        except msgspec.DecodeError:
            call = None
        deadline = time.monotonic() + call.timeout_ms / 1e3 if call is not None and call.timeout_ms > 0 else None
        if not m.lane.offer(_Call(m, query, call, deadline)):
            what = self.service if m.lane.name == "rpc" else f"{self.service}'s {m.lane.name} lane"
            query.reply_err(_encode(ErrorReply("unavailable", f"{what} is overloaded (backlog full)")),
                            encoding=zenoh.Encoding.APPLICATION_JSON)

    def _work(self, lane: _Lane) -> None:
        while (item := lane.take()) is not None:
            try:
                _serving.deadline = item.deadline
                self._serve(item.method, item.query, item.meta)
            except Exception:  # the reply itself failed (caller gone): keep serving
                log.exception("%s: could not reply on %s", self.service, item.method.key)
            finally:
                _serving.deadline = None
                item.query.drop()

    def _serve(self, m: Method, query: zenoh.Query, call: meta.CallMeta | None) -> None:
        start = time.perf_counter()
        started_ns = time.time_ns()
        try:
            payload = query.payload.to_bytes() if query.payload else b""
            if len(payload) > m.max_bytes:
                raise DomainError(f"a request of {len(payload)} bytes; {m.name} takes at most {m.max_bytes}")
            request = m.decoder.decode(payload)
            if m.request_type is not msgspec.Raw and (where := out_of_range(msgspec.to_builtins(request))) is not None:
                raise DomainError(f"{m.request_type.__name__}{where} is not a number within ±{MAX_MAGNITUDE:g}")
            reply = m.handler(request)
            if not isinstance(reply, m.reply_type):
                raise TypeError(f"handler returned {type(reply).__name__}, expected {m.reply_type.__name__}")
            body, error = _encode(reply), None
            try:
                m.reply_decoder.decode(body)  # a NaN or infinity encodes as null: the reply would break its type
            except msgspec.DecodeError as exc:
                raise BrokenReply(f"{m.name} made a reply that breaks its own type ({exc}); not sent") from exc
        except msgspec.ValidationError as exc:
            error = ErrorReply("bad_request", f"invalid {m.request_type.__name__}: {exc}")
        except msgspec.DecodeError as exc:
            error = ErrorReply("bad_request", f"malformed JSON payload for {m.request_type.__name__}: {exc}")
        except DomainError as exc:
            error = ErrorReply(exc.code, exc.message)
        except RecursionError:
            error = ErrorReply("bad_request", f"{m.request_type.__name__} nested too deeply")
        except Exception as exc:
            log.exception("%s.%s failed", self.service, m.name)
            error = ErrorReply("internal", f"{type(exc).__name__}: {exc}")
        server_ms = (time.perf_counter() - start) * 1e3
        if error is not None and len(error.message) > MAX_MESSAGE:  # never echo a huge input back
            error = ErrorReply(error.code, error.message[:MAX_MESSAGE] + f"... ({len(error.message)} characters)")
        attachment = meta.encode(meta.ReplyMeta(call.id, call.caller, call.sent_ns, server_ms, m.idempotent,
                                                recorded=self.emitter is not None)) if call else None
        if error is None:
            query.reply(query.key_expr, body, attachment=attachment)
        else:
            query.reply_err(_encode(error), encoding=zenoh.Encoding.APPLICATION_JSON)
        if self.emitter is not None and not m.name.startswith("_"):  # _health/_schema polls are not worth a record
            self.emitter.emit(served_record(self.service, self.instance or "", m, call, query, started_ns, server_ms,
                                            body if error is None else None, error))

    def close(self) -> None:
        """Stop serving: undeclare the queryables and let the workers finish what they hold."""
        for q in self._queryables:
            q.undeclare()
        self._queryables.clear()
        for lane in self._lanes.values():
            lane.close()


def served_record(service: str, instance: str, m: Method, call: meta.CallMeta | None, query: zenoh.Query,
                  started_ns: int, server_ms: float, body: bytes | None, error: ErrorReply | None) -> Exchange:
    """The callee's record of one served call. A caller that sent no (or a malformed) id or name is still
    recorded, under a fresh id and the name "unknown": the record must pass the recorder's checks."""
    rid = call.id if call is not None and is_request_id(call.id) else uuid.uuid4().hex
    caller = call.caller if call is not None and is_name(call.caller) else "unknown"
    request = query.payload.to_bytes() if query.payload else b""
    return Exchange(
        id=rid, caller=caller, callee=service, method=m.name, key=m.key, request_ns=started_ns,
        reply_ns=started_ns + int(server_ms * 1e6), latency_ms=server_ms, outcome="ok" if error is None else "error",
        request=msgspec.Raw(request if len(request) <= MAX_REQUEST_BYTES and _is_json(request) else b"null"), reply=msgspec.Raw(body) if body is not None else msgspec.UNSET,
        error=error, server_ms=server_ms, instance=instance, side="callee", paired=call is not None and call.recorded)


def _is_json(data: bytes) -> bool:
    try:
        _json_check(data)
    except msgspec.DecodeError:
        return False
    return bool(data)
