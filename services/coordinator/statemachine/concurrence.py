"""Concurrence: children run in parallel threads; an outcome map turns their outcomes into one."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Mapping

from .context import Context
from .errors import EmptyContainerError, ValidationError
from .runner import run_state
from .state import ABORTED, Child, Container, State
from .userdata import UserData
from .validation import check_children

TerminationCallback = Callable[[Mapping[str, str]], bool]


class Concurrence(Container):
    """Runs all children at once and waits for every one of them to end.

    After each child ends, `child_termination_cb(outcomes so far)` may return True to
    preempt the siblings still running; a child ending "aborted" always does. The
    outcome is the first `outcome_map` entry all of whose {child: outcome} pairs hold,
    else "aborted" if a child aborted, else `default_outcome`. A child that ignores
    preemption keeps the concurrence waiting unless it (or the concurrence) has a timeout.
    """

    def __init__(
        self,
        outcomes: Iterable[str],
        default_outcome: str,
        outcome_map: Mapping[str, Mapping[str, str]] | None = None,
        child_termination_cb: TerminationCallback | None = None,
        input_keys: Iterable[str] = (),
        output_keys: Iterable[str] = (),
        timeout: float | None = None,
    ) -> None:
        """Declare the concurrence and how its children's outcomes combine."""
        super().__init__(outcomes, input_keys, output_keys, timeout)
        self.default_outcome = default_outcome
        self.outcome_map = {outcome: dict(conditions) for outcome, conditions in (outcome_map or {}).items()}
        self.child_termination_cb = child_termination_cb
        self.children: dict[str, Child] = {}

    def add(self, label: str, state: State, remapping: Mapping[str, str] | None = None) -> Concurrence:
        """Add a child under a unique `label`."""
        if label in self.children:
            raise ValidationError(f"child label '{label}' is used twice")
        self.children[label] = Child(state, dict(remapping or {}))
        return self

    def validate(self, path: str) -> None:
        """Check the default outcome, the outcome map and the children's userdata keys, recursively."""
        if not self.children:
            raise EmptyContainerError(f"{path}: Concurrence has no children")
        if self.default_outcome not in self.outcomes:
            raise ValidationError(f"{path}: default outcome '{self.default_outcome}' is not an outcome")
        for outcome, conditions in self.outcome_map.items():
            if outcome not in self.all_outcomes:
                raise ValidationError(f"{path}: outcome map names unknown outcome '{outcome}'")
            for label, child_outcome in conditions.items():
                if label not in self.children:
                    raise ValidationError(f"{path}: outcome map for '{outcome}' names unknown child '{label}'")
                if child_outcome not in self.children[label].state.all_outcomes:
                    raise ValidationError(f"{path}/{label}: outcome map expects unknown outcome '{child_outcome}'")
        check_children(path, self.input_keys, self.output_keys, self.children)

    def run_children(self, scope: UserData, ctx: Context) -> str:
        """Start every child in its own thread, preempt siblings when asked, and combine the outcomes."""
        contexts = {label: ctx.child(label) for label in self.children}
        outcomes: dict[str, str] = {}
        errors: list[Exception] = []
        lock = threading.Lock()

        def run_child(label: str) -> None:
            """Run one child, then decide under the lock whether its siblings must stop."""
            child = self.children[label]
            outcome = run_state(child.state, scope, child.remapping, contexts[label])
            with lock:
                outcomes[label] = outcome
                try:
                    stop = outcome == ABORTED or self._terminates(outcomes)
                except Exception as error:
                    errors.append(error)
                    stop = True
            if stop:
                for other in contexts.values():
                    other.preempt()

        threads = [
            threading.Thread(target=run_child, args=(label,), name=contexts[label].path, daemon=True)
            for label in self.children
        ]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        if errors:
            raise errors[0]
        return self.combine(outcomes)

    def _terminates(self, outcomes: Mapping[str, str]) -> bool:
        """Whether the termination callback wants the running siblings preempted."""
        return self.child_termination_cb is not None and bool(self.child_termination_cb(dict(outcomes)))

    def combine(self, outcomes: Mapping[str, str]) -> str:
        """The first outcome-map entry satisfied by `outcomes`, else "aborted" if a child aborted, else the default."""
        for outcome, conditions in self.outcome_map.items():
            if all(outcomes.get(label) == expected for label, expected in conditions.items()):
                return outcome
        return ABORTED if ABORTED in outcomes.values() else self.default_outcome
