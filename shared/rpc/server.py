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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import msgspec
import zenoh

from shared.errors import DomainError
from shared.keys import instance_method_key, method_key
from shared.messages.errors import ErrorReply
from shared.rpc import meta

log = logging.getLogger(__name__)
_encode = msgspec.json.Encoder().encode
MAX_MESSAGE = 1000


@dataclass(frozen=True)
class Method:
    """One served method: its key, types and handler."""

    name: str
    key: str
    request_type: type
    reply_type: type
    handler: Callable[[Any], Any]
    decoder: msgspec.json.Decoder
    idempotent: bool


class Server:
    """Serves the methods of one service from a worker pool."""

    def __init__(self, session: zenoh.Session, service: str, workers: int = 4, backlog: int = 1024,
                 instance: str | None = None) -> None:
        self.session = session
        self.service = service
        self.instance = instance
        self.methods: dict[str, Method] = {}
        self._queryables: list[zenoh.Queryable] = []
        self._queue: queue.Queue[tuple[Method, zenoh.Query] | None] = queue.Queue(backlog)
        self._workers = [threading.Thread(target=self._work, name=f"{service}-rpc-{i}", daemon=True) for i in range(workers)]
        for w in self._workers:
            w.start()

    def add(self, name: str, request_type: type, reply_type: type, handler: Callable[[Any], Any],
            idempotent: bool = False) -> None:
        """Serve `handler(request) -> reply` on srs/v1/<service>/<name>; `idempotent`: twice has the effect of once."""
        if name in self.methods:
            raise ValueError(f"{self.service}: method {name!r} declared twice")
        m = Method(name, method_key(self.service, name), request_type, reply_type, handler, msgspec.json.Decoder(request_type), idempotent)
        self.methods[name] = m
        keys = [m.key] + ([instance_method_key(self.service, self.instance, name)] if self.instance else [])
        for key in keys:
            self._queryables.append(self.session.declare_queryable(key, functools.partial(self._enqueue, m), complete=True))

    def _enqueue(self, m: Method, query: zenoh.Query) -> None:
        """Zenoh callback: never blocks; a full backlog is answered `unavailable` at once."""
        try:
            self._queue.put_nowait((m, query))
        except queue.Full:
            query.reply_err(_encode(ErrorReply("unavailable", f"{self.service} is overloaded (backlog full)")),
                            encoding=zenoh.Encoding.APPLICATION_JSON)

    def _work(self) -> None:
        while (item := self._queue.get()) is not None:
            m, query = item
            try:
                self._serve(m, query)
            except Exception:  # the reply itself failed (caller gone): keep serving
                log.exception("%s: could not reply on %s", self.service, m.key)
            finally:
                query.drop()

    def _serve(self, m: Method, query: zenoh.Query) -> None:
        start = time.perf_counter()
        try:
            call = meta.call_meta_decoder.decode(query.attachment.to_bytes()) if query.attachment else None
        except msgspec.DecodeError:
            call = None
        try:
            request = m.decoder.decode(query.payload.to_bytes() if query.payload else b"")
            reply = m.handler(request)
            if not isinstance(reply, m.reply_type):
                raise TypeError(f"handler returned {type(reply).__name__}, expected {m.reply_type.__name__}")
            body, error = _encode(reply), None
        except msgspec.ValidationError as exc:
            error = ErrorReply("bad_request", f"invalid {m.request_type.__name__}: {exc}")
        except msgspec.DecodeError as exc:
            error = ErrorReply("bad_request", f"malformed JSON payload for {m.request_type.__name__}: {exc}")
        except DomainError as exc:
            error = ErrorReply(exc.code, exc.message)
        except Exception as exc:
            log.exception("%s.%s failed", self.service, m.name)
            error = ErrorReply("internal", f"{type(exc).__name__}: {exc}")
        server_ms = (time.perf_counter() - start) * 1e3
        if error is not None and len(error.message) > MAX_MESSAGE:  # never echo a huge input back
            error = ErrorReply(error.code, error.message[:MAX_MESSAGE] + f"... ({len(error.message)} characters)")
        attachment = meta.encode(meta.ReplyMeta(call.id, call.caller, call.sent_ns, server_ms, m.idempotent)) if call else None
        if error is None:
            query.reply(query.key_expr, body, attachment=attachment)
        else:
            query.reply_err(_encode(error), encoding=zenoh.Encoding.APPLICATION_JSON)

    def close(self) -> None:
        """Stop serving: undeclare the queryables and let the workers finish what they hold."""
        for q in self._queryables:
            q.undeclare()
        self._queryables.clear()
        for _ in self._workers:
            self._queue.put(None)
        for w in self._workers:
            w.join(timeout=5)
