"""Server side of the typed RPC: each method is a complete queryable on srs/v1/<service>/<method>.

Every replica of a service declares that same key (Zenoh routes an unaddressed get to one of them),
and, given an instance id, also srs/v1/<service>/@<instance>/<method>, so callers can spread their
calls over the replicas they see alive (shared/rpc/instances.py).

The Zenoh callback only enqueues the query; a pool of worker threads decodes, runs the handler and
replies, so a slow handler never blocks Zenoh. Bad payloads get a `bad_request` naming the field; a DomainError
(shared/errors.py) raised by a handler is answered with its code and message.
"""

from __future__ import annotations

import functools
import logging
import queue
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


class _Lane:
    """A bounded queue and the worker threads that serve it."""

    def __init__(self, server: Server, name: str, workers: int, backlog: int) -> None:
        self.name = name
        self.queue: queue.Queue[tuple[Method, zenoh.Query] | None] = queue.Queue(backlog)
        self.workers = [threading.Thread(target=server._work, args=(self.queue,), name=f"{server.service}-{name}-{i}",
                                         daemon=True) for i in range(workers)]
        for w in self.workers:
            w.start()

    def close(self) -> None:
        for _ in self.workers:
            self.queue.put(None)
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
            m.lane.queue.put_nowait((m, query))
        except queue.Full:
            what = self.service if m.lane.name == "rpc" else f"{self.service}'s {m.lane.name} lane"
            query.reply_err(_encode(ErrorReply("unavailable", f"{what} is overloaded (backlog full)")),
                            encoding=zenoh.Encoding.APPLICATION_JSON)

    def _work(self, lane: queue.Queue[tuple[Method, zenoh.Query] | None]) -> None:
        while (item := lane.get()) is not None:
            m, query = item
            try:
                self._serve(m, query)
            except Exception:  # the reply itself failed (caller gone): keep serving
                log.exception("%s: could not reply on %s", self.service, m.key)
            finally:
                query.drop()

    def _serve(self, m: Method, query: zenoh.Query) -> None:
        start = time.perf_counter()
        started_ns = time.time_ns()
        try:
            call = meta.call_meta_decoder.decode(query.attachment.to_bytes()) if query.attachment else None
        except msgspec.DecodeError:
            call = None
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
