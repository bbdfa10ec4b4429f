"""Why a KB call fails, each kind with the RPC error code the service answers with."""

from __future__ import annotations

from shared.errors import DomainError
from shared.messages.errors import ErrorCode


class KbError(DomainError):
    """Base of every KB failure: a request the KB cannot serve as asked."""

    code: ErrorCode = "bad_request"


class NoMap(KbError):
    """Nothing is loaded yet: a read before the first reset."""

    code: ErrorCode = "unavailable"


class UnknownName(KbError):
    """The request names an object, furniture piece or place the loaded map does not hold."""

    code: ErrorCode = "not_found"


class QueryTimeout(KbError):
    """A SPARQL query ran past its time limit and was stopped."""

    code: ErrorCode = "timeout"


class QueryCrashed(KbError):
    """The process that runs SPARQL queries died under a query."""

    code: ErrorCode = "internal"


class CannotWrite(KbError):
    """The store cannot take a write now (a full disk): nothing was changed; it is retried with the next write."""

    code: ErrorCode = "unavailable"


class RegionTaken(KbError):
    """A robot's reservation comes within the margin of a region another robot has reserved: it grounds again."""

    code: ErrorCode = "unavailable"
