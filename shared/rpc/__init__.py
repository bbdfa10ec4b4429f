"""Typed request/reply over Zenoh queryables, with JSON (msgspec) on the wire."""

from shared.rpc.client import Client
from shared.rpc.errors import ERROR_CODES, CallTimeout, ErrorCode, ErrorReply, NoService, RemoteError, RpcError
from shared.rpc.server import DEFAULT_REQUEST_BYTES, MAX_REQUEST_BYTES, Server, call_deadline

__all__ = ["DEFAULT_REQUEST_BYTES", "ERROR_CODES", "MAX_REQUEST_BYTES", "CallTimeout", "Client", "ErrorCode", "ErrorReply",
           "NoService", "RemoteError", "RpcError", "Server", "call_deadline"]
