"""The error reply every method may send instead of its reply: a typed code and a human message."""

from __future__ import annotations

import msgspec

from shared.messages.error_codes import ERROR_CODES, ErrorCode

__all__ = ["ERROR_CODES", "ErrorCode", "ErrorReply"]


class ErrorReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """What a server sends instead of a reply when a call fails."""

    code: ErrorCode
    message: str
