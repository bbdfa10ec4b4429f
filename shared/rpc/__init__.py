"""Typed request/reply over Zenoh queryables, with JSON (msgspec) on the wire."""

from shared.rpc.client import Client
from shared.rpc.errors import ERROR_CODES, CallTimeout, ErrorCode, ErrorReply, NoService, RemoteError, RpcError
from shared.rpc.server import Server

__all__ = ["ERROR_CODES", "CallTimeout", "Client", "ErrorCode", "ErrorReply", "NoService", "RemoteError", "RpcError", "Server"]
