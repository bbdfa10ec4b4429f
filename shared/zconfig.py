"""Zenoh session configuration: explicit endpoints, multicast scouting off, loopback by default.

A user's Zenoh configuration file (JSON5, Zenoh's own format) is merged over these defaults key by key,
so it can add TLS, tune transports or change endpoints without restating what we set.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import zenoh

from shared.errors import BadOptions, CannotListen, NoRouter
from shared.keys import DEFAULT_ENDPOINT
from shared.secure.profile import tls_endpoint, zenoh_settings


class ZenohConfigError(BadOptions):
    """A Zenoh configuration file, or an endpoint, that cannot be read or that Zenoh rejects."""


def _reason(exc: zenoh.ZError) -> str:
    """Zenoh's message without the source locations it appends ("... at /path/file.rs:61.")."""
    return re.sub(r"\s+at /\S+\.rs:\d+\.?", "", str(exc)).strip(" .[]")


def _file_leaves(data: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """(path, value) for every leaf of a parsed configuration; lists and empty objects are leaves."""
    leaves: list[tuple[str, Any]] = []
    for key, value in data.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            leaves += _file_leaves(value, path + "/")
        else:
            leaves.append((path, value))
    return leaves


def _merge_file(cfg: zenoh.Config, config_file: Path) -> None:
    """Insert every leaf of `config_file` over `cfg`; a one-line ZenohConfigError if it is unreadable or rejected."""
    import json5

    try:
        data = json5.loads(config_file.read_text())
    except (OSError, ValueError) as exc:
        raise ZenohConfigError(f"cannot read Zenoh configuration {config_file}: {exc}") from None
    if not isinstance(data, dict):
        raise ZenohConfigError(f"Zenoh configuration {config_file} is not an object")
    for path, value in _file_leaves(data):
        try:
            cfg.insert_json5(path, json.dumps(value))
        except zenoh.ZError as exc:
            raise ZenohConfigError(f"Zenoh configuration {config_file}: {path}: {_reason(exc)}") from None


def _config(mode: str, connect: list[str], listen: list[str], connect_timeout_ms: int,
            config_file: Path | None, exit_on_failure: bool = True) -> zenoh.Config:
    secure = zenoh_settings(router=mode == "router")
    if secure is not None:
        connect, listen = [tls_endpoint(e) for e in connect], [tls_endpoint(e) for e in listen]
    cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps(mode))
    try:
        cfg.insert_json5("connect/endpoints", json.dumps(connect))
        cfg.insert_json5("listen/endpoints", json.dumps(listen))
    except zenoh.ZError:
        raise ZenohConfigError(f"not a Zenoh endpoint: {', '.join(connect + listen)} "
                               "(expected <protocol>/<address>:<port>, e.g. tcp/127.0.0.1:7447)") from None
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("scouting/gossip/enabled", "false")
    if connect:
        cfg.insert_json5("connect/timeout_ms", json.dumps(connect_timeout_ms))
        cfg.insert_json5("connect/exit_on_failure", json.dumps(exit_on_failure))
    if config_file is not None:
        _merge_file(cfg, config_file)
    for path, value in (secure or {}).items():  # after the file: a file cannot switch the secure profile off
        cfg.insert_json5(path, json.dumps(value))
    return cfg


def client_config(endpoint: str = DEFAULT_ENDPOINT, connect_timeout_ms: int = 10_000,
                  config_file: Path | None = None) -> zenoh.Config:
    """A client session that connects to the router at `endpoint`, retrying up to the timeout (-1: forever)."""
    return _config("client", [endpoint], [], connect_timeout_ms, config_file)


def router_config(endpoint: str = DEFAULT_ENDPOINT, config_file: Path | None = None,
                  peers: tuple[str, ...] = ()) -> zenoh.Config:
    """A router that listens on `endpoint` and keeps connecting, in the background and forever, to the routers
    `peers` (router to router: the robot's and the server's routers form one Zenoh network)."""
    return _config("router", list(peers), [endpoint], -1, config_file, exit_on_failure=False)


def open_client(endpoint: str = DEFAULT_ENDPOINT, connect_timeout_ms: int = 10_000,
                config_file: Path | None = None) -> zenoh.Session:
    """Open a client session to the router at `endpoint`; NoRouter if none answers in time."""
    cfg = client_config(endpoint, connect_timeout_ms, config_file)
    try:
        return zenoh.open(cfg)
    except zenoh.ZError:
        raise NoRouter(f"no Zenoh router at {endpoint} (is `srs up` running?)") from None


def open_router(endpoint: str = DEFAULT_ENDPOINT, config_file: Path | None = None,
                peers: tuple[str, ...] = ()) -> zenoh.Session:
    """Run a Zenoh router inside this process (no zenohd needed); CannotListen if the endpoint is taken."""
    cfg = router_config(endpoint, config_file, peers)
    try:
        return zenoh.open(cfg)
    except zenoh.ZError as exc:
        why = "the port is taken (another `srs up`?)" if "in use" in str(exc) else _reason(exc)
        raise CannotListen(f"cannot listen on {endpoint}: {why}; choose another endpoint with --listen") from None
