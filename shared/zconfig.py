"""Zenoh session configuration: explicit endpoints, multicast scouting off, loopback by default."""

from __future__ import annotations

import json

import zenoh

from shared.keys import DEFAULT_ENDPOINT


def _config(mode: str, connect: list[str], listen: list[str], connect_timeout_ms: int) -> zenoh.Config:
    cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps(mode))
    cfg.insert_json5("connect/endpoints", json.dumps(connect))
    cfg.insert_json5("listen/endpoints", json.dumps(listen))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("scouting/gossip/enabled", "false")
    if connect:
        cfg.insert_json5("connect/timeout_ms", json.dumps(connect_timeout_ms))
        cfg.insert_json5("connect/exit_on_failure", "true")
    return cfg


def client_config(endpoint: str = DEFAULT_ENDPOINT, connect_timeout_ms: int = 10_000) -> zenoh.Config:
    """A client session that connects to the router at `endpoint`, retrying up to the timeout (-1: forever)."""
    return _config("client", [endpoint], [], connect_timeout_ms)


def router_config(endpoint: str = DEFAULT_ENDPOINT) -> zenoh.Config:
    """A router that listens on `endpoint` only."""
    return _config("router", [], [endpoint], 0)


def open_client(endpoint: str = DEFAULT_ENDPOINT, connect_timeout_ms: int = 10_000) -> zenoh.Session:
    """Open a client session to the router at `endpoint`."""
    return zenoh.open(client_config(endpoint, connect_timeout_ms))


def open_router(endpoint: str = DEFAULT_ENDPOINT) -> zenoh.Session:
    """Run a Zenoh router inside this process (no zenohd needed)."""
    return zenoh.open(router_config(endpoint))
