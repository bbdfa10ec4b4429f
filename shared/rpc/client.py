"""Client side of the typed RPC: one call, one explicit timeout, three distinct failures.

NoService: zero replies (nobody declares the key). CallTimeout: the service exists but did not
answer in time. RemoteError: the service answered with an ErrorReply. Every call is recorded.

A client made with `restart_wait_s > 0` (every service's own client) rides out a restarting callee:
when a call finds no service or times out, it waits up to that long for the callee's liveliness token
and calls once more, if that is safe: the request reached nobody (the callee was already gone when it
was sent), or the method is declared idempotent (in the callee's `_schema` and every reply's
attachment). Otherwise, or if the callee does not come back, the first failure is raised as it was.

A call goes to the live instance (replica) of the service that this process keeps least busy, or,
while none is known yet, to the shared key, where Zenoh picks one. An instance that just failed to
answer is passed over, so the retry goes to another replica while the dead one's token lingers.
"""

from __future__ import annotations

import contextlib
import math
import time
import uuid
from collections.abc import Callable
from typing import TypeVar

import msgspec
import zenoh

from shared.keys import instance_method_key, method_key
from shared.liveliness import AliveWatch, wait_alive
from shared.messages.backbone import SchemaReply, SchemaRequest
from shared.messages.record import Exchange, Outcome
from shared.recording.emitter import ExchangeEmitter
from shared.rpc import meta
from shared.rpc.errors import CallTimeout, ErrorReply, NoService, RemoteError, RpcError
from shared.rpc.instances import Instances

T = TypeVar("T")
_encode = msgspec.json.Encoder().encode
_error_decoder = msgspec.json.Decoder(ErrorReply)
SCHEMA_ASK_S = 2.0


_OUTCOMES: dict[type, Outcome] = {NoService: "no_service", CallTimeout: "timeout"}

class Client:
    """Calls methods of other services as `caller`, recording each exchange through `emitter`."""

    def __init__(self, session: zenoh.Session, caller: str, emitter: ExchangeEmitter | None = None,
                 restart_wait_s: float = 0.0, instances: Instances | None = None,
                 aliases: dict[str, str] | None = None) -> None:
        self.session = session
        self.aliases = dict(aliases or {})  # a robot's processes call "sim" and reach their own, sim/<robot>
        self.caller = caller
        self.emitter = emitter
        self.instances = instances or Instances(session)
        self.restart_wait_s = restart_wait_s
        self.retries = 0
        self._alive = AliveWatch(session) if restart_wait_s > 0 else None
        self._idempotent: dict[str, bool] = {}
        self._decoders: dict[type, msgspec.json.Decoder] = {}

    def _decoder(self, reply_type: type) -> msgspec.json.Decoder:
        if (d := self._decoders.get(reply_type)) is None:
            d = self._decoders[reply_type] = msgspec.json.Decoder(reply_type)
        return d

    def call(self, service: str, method: str, request: msgspec.Struct, reply_type: type[T], timeout: float = 5.0,
             retry: bool = True) -> T:
        """Send `request` to srs/v1/<service>/<method> and return its typed reply, or raise an RpcError; with
        retry=False a restarting callee is not waited for (the caller handles its restart itself)."""
        return self.call_raw(service, method, _encode(request), reply_type, timeout, retry)

    def call_raw(self, service: str, method: str, payload: bytes, reply_type: type[T], timeout: float = 5.0,
                 retry: bool = True) -> T:
        """As `call`, with an already encoded JSON request (replay re-sends recorded bytes)."""
        service = self.aliases.get(service, service)
        sent_to_someone = self._alive is None or self._alive.is_alive(service)
        try:
            return self._attempt(service, method, payload, reply_type, timeout)
        except (NoService, CallTimeout) as exc:
            if not retry or self._alive is None or (idempotent := self._back(service, method)) is None:
                raise
            reached_nobody = isinstance(exc, NoService) and not sent_to_someone
            if not (reached_nobody or idempotent):
                raise
            self.retries += 1
            return self._attempt(service, method, payload, reply_type, timeout)

    def _back(self, service: str, method: str) -> bool | None:
        """Wait (bounded) until `service` answers again; then whether it declares `method` idempotent, else None.

        Its token alone does not prove it: the router may still hold the token of the process that just died."""
        deadline = time.monotonic() + self.restart_wait_s
        while (left := deadline - time.monotonic()) > 0:
            try:
                wait_alive("", service, left, session=self.session)
                return self._declared(service, method, min(SCHEMA_ASK_S, left))
            except TimeoutError:
                return None
            except NoService:
                time.sleep(0.05)  # the old token, not yet withdrawn
            except RpcError:
                return None
        return None

    def departures(self, service: str) -> int:
        """How often `service`'s liveliness token has gone since this client began (0 without a restart watch)."""
        return self._alive.departures(self.aliases.get(service, service)) if self._alive is not None else 0

    def departures_told(self, service: str, fn: Callable[[], None]) -> contextlib.AbstractContextManager[None]:
        """Within the block, `fn` is called (in a Zenoh callback: it must not block) when `service`'s token goes;
        a client without a restart watch never calls it."""
        if self._alive is None:
            return contextlib.nullcontext()
        return self._alive.departures_told(self.aliases.get(service, service), fn)

    def idempotent(self, service: str, method: str) -> bool:
        """Whether `service` declares `method` safe to call twice: from its replies, else from its `_schema`."""
        key = method_key(service, method)
        if key not in self._idempotent:
            try:
                return self._declared(service, method, SCHEMA_ASK_S)
            except RpcError:
                return False  # unknown: not safe
        return self._idempotent[key]

    def _declared(self, service: str, method: str, timeout: float) -> bool:
        """Ask `service`'s `_schema` whether `method` is idempotent (and remember it)."""
        got = self._attempt(service, "_schema", _encode(SchemaRequest(method=method)), SchemaReply, timeout)
        self._idempotent[method_key(service, method)] = bool(got.idempotent)
        return bool(got.idempotent)

    def call_instance(self, service: str, instance: str, method: str, request: msgspec.Struct, reply_type: type[T],
                      timeout: float = 5.0) -> T:
        """As `call`, to one given instance of `service` and without retry (status asks every replica and launcher)."""
        return self._attempt(service, method, _encode(request), reply_type, timeout, instance)

    def _attempt(self, service: str, method: str, payload: bytes, reply_type: type[T], timeout: float,
                 instance: str | None = None) -> T:
        """One query (to `instance`, or to the one this process keeps least busy), recorded, its outcome typed."""
        logical = method_key(service, method)
        rid = uuid.uuid4().hex
        sent_ns = time.time_ns()
        start = time.perf_counter()
        attachment = meta.encode(meta.CallMeta(rid, self.caller, sent_ns, recorded=self.emitter is not None,
                                               timeout_ms=timeout * 1e3 if math.isfinite(timeout) else 0.0))
        paired = False  # whether the callee records this call too: then the recorder joins the two records
        body: bytes | None = None
        error: RpcError | None = None
        server_ms: float | None = None
        with self.instances.calling(service, instance) as instance:
            key = logical if instance is None else instance_method_key(service, instance, method)
            for reply in self.session.get(key, payload=payload, attachment=attachment, timeout=timeout):
                if reply.ok is not None:
                    body = reply.ok.payload.to_bytes()
                    if reply.ok.attachment is not None:
                        back = meta.reply_meta_decoder.decode(reply.ok.attachment.to_bytes())
                        server_ms = back.server_ms
                        paired = back.recorded
                        self._idempotent[logical] = back.idempotent
                    break
                assert reply.err is not None  # a reply is either ok or err
                raw = reply.err.payload.to_bytes()
                if reply.err.encoding != zenoh.Encoding.APPLICATION_JSON and raw == b"Timeout":
                    error = CallTimeout(key, timeout)  # Zenoh's own (the router's or the session's), not a service's
                else:
                    error = _remote_error(raw)
                    paired = True  # a service answered: services record what they serve
                break
            else:
                error = NoService(key)
        if instance is not None and isinstance(error, (NoService, CallTimeout)):
            self.instances.suspect(service, instance)
        latency_ms = (time.perf_counter() - start) * 1e3
        result: T | None = None
        if body is not None:
            try:
                result = self._decoder(reply_type).decode(body)
            except msgspec.DecodeError as exc:
                error = RemoteError("internal", f"{key} replied with an invalid {reply_type.__name__}: {exc}")
        self._record(rid, service, method, instance or "", sent_ns, latency_ms, payload, body, error, server_ms, paired)
        if error is not None:
            raise error
        return result  # type: ignore[return-value]

    def _record(self, rid: str, service: str, method: str, instance: str, sent_ns: int, latency_ms: float,
                payload: bytes, body: bytes | None, error: RpcError | None, server_ms: float | None,
                paired: bool = False) -> None:
        if self.emitter is None:
            return
        outcome: Outcome = "ok" if error is None else _OUTCOMES.get(type(error), "error")
        self.emitter.emit(Exchange(
            id=rid, caller=self.caller, callee=service, method=method, key=method_key(service, method), instance=instance,
            request_ns=sent_ns, reply_ns=sent_ns + int(latency_ms * 1e6), latency_ms=latency_ms, outcome=outcome,
            request=msgspec.Raw(payload or b"null"), reply=msgspec.Raw(body) if body is not None else msgspec.UNSET,
            error=error.to_reply() if error is not None else None, server_ms=server_ms, paired=paired,
        ))

    def close(self) -> None:
        """Stop watching liveliness (the session is the owner's to close)."""
        if self._alive is not None:
            self._alive.close()
        self.instances.close()


def _remote_error(raw: bytes) -> RemoteError:
    try:
        e = _error_decoder.decode(raw)
        return RemoteError(e.code, e.message)
    except msgspec.DecodeError:
        return RemoteError("internal", raw.decode("utf-8", "replace"))
