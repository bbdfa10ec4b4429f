"""The one set of command-line options for Zenoh endpoints, shared by every `srs` command: `--connect` (a client's
router), `--listen` (a router's endpoint) and `--zenoh-config FILE`, handed to the command as one ZenohOptions.
Zenoh itself is imported only when a session opens, so that `srs --help` stays fast."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from shared.keys import DEFAULT_ENDPOINT

if TYPE_CHECKING:
    from zenoh import Session

# How long a command-line client keeps retrying a router: long enough for one just starting, short enough
# that "nothing is running" is said at once.
CLI_CONNECT_TIMEOUT_MS = 1000

CONNECT_HELP = "Router endpoint to connect to."
LISTEN_HELP = "Router endpoint to listen on (loopback by default)."
PEER_HELP = "Another router to connect to, router to router (repeatable), e.g. the server's from the robot."
CONFIG_HELP = "Zenoh configuration file (JSON5), merged over our defaults: TLS, transports, other endpoints."


@dataclass(frozen=True)
class ZenohOptions:
    """What the command line says about Zenoh: the router to connect to or listen on, and a configuration file."""

    connect: str = DEFAULT_ENDPOINT
    listen: str = DEFAULT_ENDPOINT
    config_file: Path | None = None
    peers: tuple[str, ...] = ()  # other routers this one connects to (a robot's router to the server's)

    def open_client(self, connect_timeout_ms: int = CLI_CONNECT_TIMEOUT_MS) -> Session:
        """A client session to `connect`."""
        from shared.zconfig import open_client

        return open_client(self.connect, connect_timeout_ms, self.config_file)

    def open_router(self) -> Session:
        """A router listening on `listen`."""
        from shared.zconfig import open_router

        return open_router(self.listen, self.config_file, self.peers)

    def connect_args(self) -> list[str]:
        """The command-line flags that give a child process these options' `connect` and configuration file."""
        return ["--connect", self.connect] + (["--zenoh-config", str(self.config_file)] if self.config_file else [])


def zenoh_options(connect: bool = True, listen: bool = False, connect_default: str | None = DEFAULT_ENDPOINT,
                  connect_help: str = CONNECT_HELP, listen_help: str = LISTEN_HELP
                  ) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Add --connect and/or --listen and --zenoh-config to a command; it receives them as `zenoh: ZenohOptions`
    (and, when `connect_default` is None, `connect_given: bool` telling whether --connect was given). A command
    that runs a router (`listen`) also gets --peer-router."""

    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def command(*args: Any, zenoh_connect: str | None = None, zenoh_listen: str | None = None,
                    zenoh_config: Path | None = None, zenoh_peers: tuple[str, ...] = (), **kwargs: Any) -> Any:
            if connect and connect_default is None:
                kwargs["connect_given"] = zenoh_connect is not None
            kwargs["zenoh"] = ZenohOptions(connect=zenoh_connect or DEFAULT_ENDPOINT,
                                           listen=zenoh_listen or DEFAULT_ENDPOINT, config_file=zenoh_config,
                                           peers=tuple(zenoh_peers))
            return fn(*args, **kwargs)

        options = [click.option("--zenoh-config", "zenoh_config", metavar="FILE", default=None, help=CONFIG_HELP,
                                type=click.Path(exists=True, dir_okay=False, path_type=Path))]
        if listen:
            options.append(click.option("--listen", "zenoh_listen", metavar="ENDPOINT", default=DEFAULT_ENDPOINT,
                                        show_default=True, help=listen_help))
            options.append(click.option("--peer-router", "zenoh_peers", metavar="ENDPOINT", multiple=True, help=PEER_HELP))
        if connect:
            options.append(click.option("--connect", "zenoh_connect", metavar="ENDPOINT", default=connect_default,
                                        show_default=connect_default is not None, help=connect_help))
        for option in options:
            command = option(command)
        return command

    return decorate
