"""States and helpers shared by the state-machine tests (no tests here)."""

from __future__ import annotations

import threading
from collections.abc import Iterable
from typing import Any

from services.coordinator.statemachine import (
    PREEMPTED,
    CancelToken,
    Context,
    Event,
    FunctionState,
    State,
    UserDataView,
    run,
)

LONG_S = 30.0


def const(outcome: str, outcomes: Iterable[str] | None = None, **keys: Iterable[str]) -> FunctionState:
    """A state that returns `outcome` at once."""
    return FunctionState(lambda ud, ctx: outcome, outcomes or [outcome], **keys)


def recorder(name: str, ran: list[str]) -> FunctionState:
    """A state that appends `name` to `ran` and returns "done"."""

    def record(ud: UserDataView, ctx: Context) -> str:
        ran.append(name)
        return "done"

    return FunctionState(record, ["done"])


def writer(key: str, value: object, input_keys: Iterable[str] = ()) -> FunctionState:
    """A state that writes `value` to output key `key` and returns "done"."""

    def write(ud: UserDataView, ctx: Context) -> str:
        ud[key] = value
        return "done"

    return FunctionState(write, ["done"], input_keys, [key])


class Blocker(State):
    """Waits until preempted (then "preempted") or released (then "done"); says when it started."""

    def __init__(self, timeout: float | None = None) -> None:
        """A blocker with outcomes "done"."""
        super().__init__(["done"], timeout=timeout)
        self.started = threading.Event()
        self.release = threading.Event()
        self.preempted = threading.Event()

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Block until released or preempted, cancelling nothing."""
        self.started.set()
        with ctx.on_preempt(self.release.set):
            self.release.wait(LONG_S)
        if ctx.preempt_requested:
            self.preempted.set()
            return PREEMPTED
        return "done"


class Stubborn(State):
    """Ignores preemption entirely: returns "done" only when the test releases it."""

    def __init__(self, timeout: float | None = None) -> None:
        """A stubborn state with outcome "done"."""
        super().__init__(["done"], output_keys=["late"], timeout=timeout)
        self.started = threading.Event()
        self.release = threading.Event()
        self.finished = threading.Event()
        self.write_error: BaseException | None = None

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Block on the release event, then try to write userdata."""
        self.started.set()
        self.release.wait(LONG_S)
        try:
            ud["late"] = True
        except Exception as error:
            self.write_error = error
        self.finished.set()
        return "done"


def preempt_when_started(state: State, started: Iterable[threading.Event], **run_options: Any) -> list[str]:
    """Run `state` in a thread, preempt it once every `started` event is set; [outcome], or [] if it hung."""
    token = CancelToken()
    outcome: list[str] = []
    runner = threading.Thread(target=lambda: outcome.append(run(state, token=token, **run_options)), daemon=True)
    runner.start()
    assert all(event.wait(LONG_S) for event in started)
    token.preempt()
    runner.join(LONG_S)
    return outcome


def join_threads(name: str) -> None:
    """Wait for the worker threads running the state at path `name` (e.g. abandoned ones) to end."""
    for thread in threading.enumerate():
        if thread.name == name:
            thread.join(LONG_S)


def paths(events: list[Event], kind: str) -> list[str]:
    """The paths of the events of one kind, in order."""
    return [event.path for event in events if event.kind == kind]


def outcome_of(events: list[Event], path: str) -> Event:
    """The outcome event of the state at `path`."""
    return next(event for event in events if event.kind == "outcome" and event.path == path)
