"""The one domain error model: every service's own failures derive from DomainError, whose `code` is the typed
error the RPC server answers with (shared.messages.errors.ErrorCode)."""

from __future__ import annotations

from shared.messages.errors import ErrorCode


class DomainError(ValueError):
    """Base of every service's domain failure; subclasses set `code`."""

    code: ErrorCode = "bad_request"
