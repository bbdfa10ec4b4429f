"""A child process that must not outlive its parent: the launcher's services, the KB's query processes, the planner's
solve processes. Two ways, for two kinds of parent thread:

- `die_with_parent`: the kernel signals the child when the parent's thread that started it ends (PR_SET_PDEATHSIG,
  prctl(2)), so only for children started by a thread that lives as long as its process; no thread of the child's;
- `watch_parent`: a thread of the child's polls its parent's pid, whichever thread started it.

Either way a parent that died before the child looked (the child was already handed to another process) is seen
at once.
"""

from __future__ import annotations

import ctypes
import os
import signal
import threading
import time
from collections.abc import Callable

_PR_SET_PDEATHSIG = 1
POLL_S = 0.2


def _leave() -> None:
    os._exit(1)


def die_with_parent(parent: int, sig: signal.Signals = signal.SIGKILL) -> None:
    """Have the kernel send `sig` to this process when `parent` (its parent's thread that started it) ends; exit at
    once if `parent` is no longer its parent (it died before the request took hold). Safe before exec (a preexec_fn)."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, sig)
    if os.getppid() != parent:
        _leave()


def watch_parent(parent: int, gone: Callable[[], None] = _leave, poll_s: float = POLL_S) -> threading.Thread:
    """A daemon thread that calls `gone` (default: exit at once) within `poll_s` of `parent` no longer being this
    process's parent."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        gone()

    thread = threading.Thread(target=watch, name="parent-watch", daemon=True)
    thread.start()
    return thread
