"""Call metadata carried in Zenoh attachments: request id, caller and send time out, the same plus
server handling time back. Kept out of the payload so that payloads are exactly the typed messages."""

from __future__ import annotations

import msgspec


class CallMeta(msgspec.Struct, frozen=True):
    """Attachment of a request."""

    id: str
    caller: str
    sent_ns: int
    recorded: bool = False  # the caller records this call (the callee's record will be joined with it)
    timeout_ms: float = 0.0  # how long the caller waits for the reply (0: not said); the callee drops a call given up


class ReplyMeta(msgspec.Struct, frozen=True):
    """Attachment of a reply: the request's metadata echoed, plus how long the handler took."""

    id: str
    caller: str
    sent_ns: int
    server_ms: float
    idempotent: bool = False  # the method may be called twice with the same effect (a client may retry it)
    recorded: bool = False  # the callee records this call too


call_meta_decoder = msgspec.json.Decoder(CallMeta)
reply_meta_decoder = msgspec.json.Decoder(ReplyMeta)
encode = msgspec.json.Encoder().encode
