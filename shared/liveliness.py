"""Who is alive: the services whose liveliness tokens (@srs/v1/alive/<service>) are declared now."""

from __future__ import annotations

import contextlib
import time

import zenoh

from shared.keys import ALIVE_PREFIX
from shared.zconfig import open_client


def alive_services(session: zenoh.Session) -> set[str]:
    """Names of the services whose liveliness tokens are declared now."""
    return {str(r.ok.key_expr).rsplit("/", 1)[-1] for r in session.liveliness().get(f"{ALIVE_PREFIX}/*", timeout=1.0) if r.ok}


def wait_alive(endpoint: str, name: str, timeout: float, session: zenoh.Session | None = None, present: bool = True) -> None:
    """Wait until service `name` is alive (or, with present=False, gone); TimeoutError otherwise."""
    with contextlib.ExitStack() as stack:
        s = session or stack.enter_context(contextlib.closing(open_client(endpoint)))
        deadline = time.monotonic() + timeout
        while (name in alive_services(s)) != present:
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {name!r} {'not alive' if present else 'still alive'} after {timeout} s")
            time.sleep(0.05)
