"""Client side of the typed RPC: one call, one explicit timeout, three distinct failures.

NoService: zero replies (nobody declares the key). CallTimeout: the service exists but did not
answer in time. RemoteError: the service answered with an ErrorReply. Every call is recorded.
"""

from __future__ import annotations

import time
import uuid
from typing import TypeVar

import msgspec
import zenoh

from shared.messages.record import Exchange
from shared.recording.emitter import ExchangeEmitter
from shared.rpc import meta
from shared.rpc.errors import CallTimeout, ErrorReply, NoService, RemoteError, RpcError
from shared.keys import method_key

T = TypeVar("T")
_encode = msgspec.json.Encoder().encode
_error_decoder = msgspec.json.Decoder(ErrorReply)


class Client:
    """Calls methods of other services as `caller`, recording each exchange through `emitter`."""

    def __init__(self, session: zenoh.Session, caller: str, emitter: ExchangeEmitter | None = None) -> None:
        self.session = session
        self.caller = caller
        self.emitter = emitter
        self._decoders: dict[type, msgspec.json.Decoder] = {}

    def _decoder(self, reply_type: type) -> msgspec.json.Decoder:
        if (d := self._decoders.get(reply_type)) is None:
            d = self._decoders[reply_type] = msgspec.json.Decoder(reply_type)
        return d

    def call(self, service: str, method: str, request: msgspec.Struct, reply_type: type[T], timeout: float = 5.0) -> T:
        """Send `request` to srs/v1/<service>/<method> and return its typed reply, or raise an RpcError."""
        return self.call_raw(service, method, _encode(request), reply_type, timeout)

    def call_raw(self, service: str, method: str, payload: bytes, reply_type: type[T], timeout: float = 5.0) -> T:
        """As `call`, with an already encoded JSON request (replay re-sends recorded bytes)."""
        key = method_key(service, method)
        rid = uuid.uuid4().hex
        sent_ns = time.time_ns()
        start = time.perf_counter()
        attachment = meta.encode(meta.CallMeta(rid, self.caller, sent_ns))
        body: bytes | None = None
        error: RpcError | None = None
        server_ms: float | None = None
        for reply in self.session.get(key, payload=payload, attachment=attachment, timeout=timeout):
            if reply.ok is not None:
                body = reply.ok.payload.to_bytes()
                if reply.ok.attachment is not None:
                    server_ms = meta.reply_meta_decoder.decode(reply.ok.attachment.to_bytes()).server_ms
                break
            raw = reply.err.payload.to_bytes()
            if reply.err.encoding != zenoh.Encoding.APPLICATION_JSON and raw == b"Timeout":
                error = CallTimeout(key, timeout)  # Zenoh's own (the router's or the session's), not a service's
            else:
                error = _remote_error(raw)
            break
        else:
            error = NoService(key)
        latency_ms = (time.perf_counter() - start) * 1e3
        result: T | None = None
        if body is not None:
            try:
                result = self._decoder(reply_type).decode(body)
            except msgspec.DecodeError as exc:
                error = RemoteError("internal", f"{key} replied with an invalid {reply_type.__name__}: {exc}")
        self._record(rid, service, method, key, sent_ns, latency_ms, payload, body, error, server_ms)
        if error is not None:
            raise error
        return result  # type: ignore[return-value]

    def _record(self, rid: str, service: str, method: str, key: str, sent_ns: int, latency_ms: float,
                payload: bytes, body: bytes | None, error: RpcError | None, server_ms: float | None) -> None:
        if self.emitter is None:
            return
        outcome = "ok" if error is None else {NoService: "no_service", CallTimeout: "timeout"}.get(type(error), "error")
        self.emitter.emit(Exchange(
            id=rid, caller=self.caller, callee=service, method=method, key=key,
            request_ns=sent_ns, reply_ns=sent_ns + int(latency_ms * 1e6), latency_ms=latency_ms, outcome=outcome,
            request=msgspec.Raw(payload or b"null"), reply=msgspec.Raw(body if body is not None else b"null"),
            error=error.to_reply() if error is not None else None, server_ms=server_ms,
        ))


def _remote_error(raw: bytes) -> RemoteError:
    try:
        e = _error_decoder.decode(raw)
        return RemoteError(e.code, e.message)
    except msgspec.DecodeError:
        return RemoteError("internal", raw.decode("utf-8", "replace"))
