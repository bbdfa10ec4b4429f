"""What the recorder receives: one Exchange per RPC call, sent by the caller's process."""

from __future__ import annotations

from typing import Literal

import msgspec

from shared.messages.errors import ErrorReply

Outcome = Literal["ok", "error", "no_service", "timeout"]
Side = Literal["caller", "callee", "both"]


class Exchange(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A request and what came of it: correlation id, endpoints, times (ns since epoch), payloads.

    `seq` numbers the records of one process so that the recorder counts what was dropped in between.
    The callee records what it serves too (side "callee": times are its own, `caller` is what the request
    claimed), so a call is logged whoever made it; the recorder joins the two records of one id.
    """

    id: str
    caller: str
    callee: str
    method: str
    key: str
    request_ns: int
    reply_ns: int
    latency_ms: float
    outcome: Outcome
    request: msgspec.Raw
    reply: msgspec.Raw | msgspec.UnsetType = msgspec.UNSET  # the reply's JSON; left out when there is none
    error: ErrorReply | None = None
    server_ms: float | None = None
    process: str = ""
    seq: int = 0
    instance: str = ""  # which replica of the callee was asked ("" when Zenoh chose, on the shared key)
    side: Side = "caller"  # who sent the record; "both": the recorder joined the caller's and the callee's by id
    paired: bool = False  # the other end records this call too: the recorder waits briefly to join the two
    served_ns: int | None = None  # when the callee started on the request (its clock), once the callee's record is in
