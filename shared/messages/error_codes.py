"""The typed error codes, apart from the ErrorReply message so the error model (shared/errors.py)
needs no msgspec: importing msgspec costs a command line tool ~15 ms at start-up."""

from __future__ import annotations

from typing import Literal

ErrorCode = Literal["bad_request", "not_found", "unreachable", "no_solution", "timeout", "unavailable", "internal"]
ERROR_CODES: tuple[str, ...] = ErrorCode.__args__  # type: ignore[attr-defined]
