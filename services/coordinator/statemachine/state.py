"""States with named outcomes, and the three outcomes every state may end with.

Standard outcomes, which every state may return whether or not it declares them:
- "preempted": the state was asked to stop (or was asked before it started);
- "timeout": the state ran longer than its `timeout`;
- "aborted": the state raised or returned an undeclared outcome; the error text is
  kept in the "outcome" introspection event of that state.
A container passes a standard outcome of a child up as its own unless a transition
handles it.
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Callable, Iterable

from .context import Context
from .userdata import UserData, UserDataView

PREEMPTED = "preempted"
TIMEOUT = "timeout"
ABORTED = "aborted"
STANDARD_OUTCOMES = frozenset({PREEMPTED, TIMEOUT, ABORTED})


class State(abc.ABC):
    """A unit of work that ends with one of its named outcomes."""

    def __init__(
        self,
        outcomes: Iterable[str],
        input_keys: Iterable[str] = (),
        output_keys: Iterable[str] = (),
        timeout: float | None = None,
    ) -> None:
        """Declare outcomes and userdata keys; with `timeout` (seconds) the state ends "timeout" when late."""
        self.outcomes = tuple(dict.fromkeys(outcomes))
        self.input_keys = tuple(dict.fromkeys(input_keys))
        self.output_keys = tuple(dict.fromkeys(output_keys))
        self.timeout = timeout

    @property
    def all_outcomes(self) -> frozenset[str]:
        """The declared outcomes plus the standard ones."""
        return frozenset(self.outcomes) | STANDARD_OUTCOMES

    @abc.abstractmethod
    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Do the work and return an outcome; check `ctx.preempt_requested` or use `ctx.wait` to stay preemptible."""

    def validate(self, path: str) -> None:  # noqa: B027 - a leaf has nothing to check; containers override
        """Check the wiring below this state, raising ValidationError naming the state; leaves have none."""


class FunctionState(State):
    """A state whose work is a plain function `fn(ud, ctx) -> outcome`."""

    def __init__(
        self,
        fn: Callable[[UserDataView, Context], str],
        outcomes: Iterable[str],
        input_keys: Iterable[str] = (),
        output_keys: Iterable[str] = (),
        timeout: float | None = None,
    ) -> None:
        """Wrap `fn` with the declared outcomes and keys."""
        super().__init__(outcomes, input_keys, output_keys, timeout)
        self.fn = fn

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Call the wrapped function."""
        return self.fn(ud, ctx)


@dataclasses.dataclass
class Child:
    """A state placed in a container, with its userdata remapping {local key: container key}."""

    state: State
    remapping: dict[str, str]


class Container(State):
    """A state made of child states, running them against a userdata scope of its own."""

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Copy input keys into a fresh scope, run the children, copy output keys back (also on failure)."""
        scope = UserData({key: ud[key] for key in self.input_keys if key in ud})
        try:
            return self.run_children(scope, ctx)
        finally:
            for key in self.output_keys:
                if key in scope:
                    ud[key] = scope[key]

    @abc.abstractmethod
    def run_children(self, scope: UserData, ctx: Context) -> str:
        """Run the children against `scope` and return the container's outcome."""
