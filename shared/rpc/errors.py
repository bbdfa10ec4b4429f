"""Typed RPC errors on the client and handler side; the wire message is shared.messages.errors.ErrorReply."""

from __future__ import annotations

from shared.errors import DomainError
from shared.messages.errors import ERROR_CODES, ErrorCode, ErrorReply

__all__ = ["ERROR_CODES", "CallTimeout", "ErrorCode", "ErrorReply", "NoService", "RemoteError", "RpcError"]


class RpcError(DomainError):
    """Base of every RPC failure; a handler may raise it to send a typed error reply, as any DomainError."""

    def __init__(self, code: ErrorCode, message: str) -> None:
        if code not in ERROR_CODES:
            raise ValueError(f"unknown error code {code!r}; one of {', '.join(ERROR_CODES)}")
        super().__init__(message, code)

    def __str__(self) -> str:
        return f"{self.code}: {self.message}"

    def to_reply(self) -> ErrorReply:
        return ErrorReply(self.code, self.message)


class RemoteError(RpcError):
    """The service answered with an error reply."""


class NoService(RpcError):
    """Nobody serves the key: zero replies and no matching queryable."""

    def __init__(self, key: str) -> None:
        super().__init__("unavailable", f"no service answers {key}")
        self.key = key


class CallTimeout(RpcError):
    """A service matches the key but did not answer within the timeout."""

    def __init__(self, key: str, timeout: float) -> None:
        super().__init__("timeout", f"{key} did not answer within {timeout:g} s")
        self.key = key
        self.timeout = timeout
