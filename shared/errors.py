"""The one error model: a service's core raises a DomainError (or a subclass) in its own terms, with the typed
code its RPC reply carries; the RPC server maps it to an ErrorReply and the `srs` command to a one-line message."""

from __future__ import annotations

from shared.messages.error_codes import ERROR_CODES, ErrorCode


class DomainError(ValueError):
    """A failure worth telling a caller about: `code` says which kind (a shared.messages.errors code). A ValueError,
    so code that guards a parse or a lookup with `except ValueError` keeps working."""

    code: ErrorCode = "bad_request"

    def __init__(self, message: str, code: ErrorCode | None = None) -> None:
        if code is not None and code not in ERROR_CODES:
            raise ValueError(f"unknown error code {code!r}; one of {', '.join(ERROR_CODES)}")
        super().__init__(message)
        if code is not None:
            self.code = code

    @property
    def message(self) -> str:
        """The human message, without the code."""
        return str(self.args[0]) if self.args else ""


class NoRouter(DomainError):
    """No Zenoh router answers at the endpoint: nothing is running there."""

    code: ErrorCode = "unavailable"


class CannotListen(DomainError):
    """A router cannot listen on its endpoint (taken by another process, or not an address of this machine)."""

    code: ErrorCode = "unavailable"


class BadOptions(DomainError):
    """A service started with options it does not know or cannot parse."""

    code: ErrorCode = "bad_request"


class KeyClash(DomainError):
    """A service declares a topic on the key of one of its methods: the method's exchange records and the topic's
    publications would share one key, and one channel of the log."""

    code: ErrorCode = "bad_request"
