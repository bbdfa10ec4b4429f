"""Running one state: introspection, exceptions, timeouts, and preempts that are never lost.

Rules the runner applies to every state, leaf or container:
- preempted before it starts, the state does not run and ends "preempted" (it emits
  an "outcome" event but no "enter" event);
- preempted before it returns, it ends "preempted" whatever it returned, so a preempt
  racing with a finishing child is never reported as serviced when it was not;
- an exception or an undeclared outcome ends it "aborted", the traceback going into
  the "outcome" event;
- with `state.timeout`, the state runs in a worker thread; when the time is up the
  runner preempts it (cancel callbacks run), gives it PREEMPT_GRACE_S to stop, then
  abandons the thread if it ignored the preempt. Either way the state ends "timeout".
  An abandoned thread is a daemon left to finish alone: its events are dropped and
  its userdata reads and writes raise AbandonedStateError.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Iterable, Mapping, MutableMapping
from typing import Any

from .context import Context
from .errors import ValidationError
from .introspection import EventSink, Listener
from .preemption import CancelToken
from .state import ABORTED, PREEMPTED, TIMEOUT, State
from .userdata import UserData, UserDataView

PREEMPT_GRACE_S = 0.25


def run(
    state: State,
    userdata: UserData | MutableMapping[str, Any] | None = None,
    *,
    token: CancelToken | None = None,
    listeners: Iterable[Listener] = (),
    label: str = "ROOT",
) -> str:
    """Validate and run a top-level state; preempt it from any thread through `token`."""
    state.validate(label)
    store = userdata if isinstance(userdata, UserData) else UserData(userdata)
    missing = [key for key in state.input_keys if key not in store]
    if missing:
        raise ValidationError(f"{label}: userdata lacks input keys {missing}")
    ctx = Context((token or CancelToken()).child(), label, EventSink(listeners))
    return run_state(state, store, {}, ctx)


def run_state(state: State, store: UserData, remapping: Mapping[str, str], ctx: Context) -> str:
    """Run `state` on its container's `store` under `ctx`, emitting "enter" and "outcome" events."""
    inner = ctx if state.timeout is None else ctx.isolated()
    view = UserDataView(store, state.input_keys, state.output_keys, remapping, inner)
    if ctx.preempt_requested:
        ctx.emit("outcome", view.keys(), PREEMPTED)
        return PREEMPTED
    ctx.emit("enter", view.keys())
    if state.timeout is None:
        outcome, error = _execute(state, view, inner)
    else:
        outcome, error = _execute_with_timeout(state, state.timeout, view, inner)
    if outcome != TIMEOUT and ctx.preempt_requested:
        outcome = PREEMPTED
    ctx.emit("outcome", view.keys(), outcome, error)
    return outcome


def _execute(state: State, view: UserDataView, ctx: Context) -> tuple[str, str | None]:
    """Call `state.execute`, turning an exception or undeclared outcome into "aborted" with its reason."""
    try:
        outcome = state.execute(view, ctx)
    except Exception:
        return ABORTED, traceback.format_exc()
    if outcome not in state.all_outcomes:
        return ABORTED, f"{ctx.path}: returned undeclared outcome {outcome!r}; declared {sorted(state.outcomes)}"
    return outcome, None


def _execute_with_timeout(state: State, seconds: float, view: UserDataView, ctx: Context) -> tuple[str, str | None]:
    """Run the state in a worker thread, preempting then abandoning it when `seconds` have passed."""
    result: list[tuple[str, str | None]] = []
    worker = threading.Thread(target=lambda: result.append(_execute(state, view, ctx)), name=ctx.path, daemon=True)
    worker.start()
    worker.join(seconds)
    if not worker.is_alive():
        return result[0]
    ctx.preempt()
    worker.join(PREEMPT_GRACE_S)
    if not worker.is_alive():
        return TIMEOUT, None
    ctx.abandon()
    return TIMEOUT, f"{ctx.path}: ignored preemption after its {seconds} s timeout and was abandoned"
