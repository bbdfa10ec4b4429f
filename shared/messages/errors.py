"""The error reply every method may send instead of its reply: a typed code and a human message."""

from __future__ import annotations

from typing import Literal

import msgspec

ErrorCode = Literal["bad_request", "not_found", "unreachable", "no_solution", "timeout", "unavailable", "internal"]
ERROR_CODES: tuple[str, ...] = ErrorCode.__args__  # type: ignore[attr-defined]


class ErrorReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """What a server sends instead of a reply when a call fails."""

    code: ErrorCode
    message: str
