"""StateMachine: children connected by outcome transitions, run one at a time."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping

from .context import Context
from .errors import EmptyContainerError, ValidationError
from .runner import run_state
from .state import PREEMPTED, Child, Container, State
from .userdata import UserData
from .validation import check_children


@dataclasses.dataclass
class Entry(Child):
    """A child of a machine, with where each of its outcomes leads."""

    transitions: dict[str, str]


class StateMachine(Container):
    """Runs its start state, then follows transitions until one names an outcome of the machine.

    An outcome with no transition that is also an outcome of the machine (standard
    outcomes always are) ends the machine with that outcome.
    """

    def __init__(
        self,
        outcomes: Iterable[str],
        input_keys: Iterable[str] = (),
        output_keys: Iterable[str] = (),
        start: str | None = None,
        timeout: float | None = None,
    ) -> None:
        """Declare the machine; `start` defaults to the first state added."""
        super().__init__(outcomes, input_keys, output_keys, timeout)
        self.start = start
        self.states: dict[str, Entry] = {}

    def add(
        self,
        label: str,
        state: State,
        transitions: Mapping[str, str] | None = None,
        remapping: Mapping[str, str] | None = None,
    ) -> StateMachine:
        """Add a child under a unique `label`; `transitions` map its outcomes to labels or machine outcomes."""
        if label in self.states:
            raise ValidationError(f"state label '{label}' is used twice")
        if label in self.all_outcomes:
            raise ValidationError(f"state label '{label}' is also an outcome of the machine")
        self.states[label] = Entry(state, dict(remapping or {}), dict(transitions or {}))
        return self

    @property
    def start_label(self) -> str:
        """The label execution begins at."""
        return self.start if self.start is not None else next(iter(self.states))

    def target(self, label: str, outcome: str) -> str:
        """Where `outcome` of child `label` leads: a child label or an outcome of the machine."""
        return self.states[label].transitions.get(outcome, outcome)

    def leaving(self, label: str) -> list[str]:
        """The outcomes of child `label` that lead somewhere: its declared ones plus explicitly mapped ones."""
        entry = self.states[label]
        return list(dict.fromkeys([*entry.state.outcomes, *entry.transitions]))

    def validate(self, path: str) -> None:
        """Check start, transitions, unmapped outcomes and userdata keys of every child, recursively."""
        if not self.states:
            raise EmptyContainerError(f"{path}: {type(self).__name__} has no states")
        if self.start_label not in self.states:
            raise ValidationError(f"{path}: start state '{self.start_label}' was never added")
        for label, entry in self.states.items():
            child = f"{path}/{label}"
            for outcome in entry.transitions:
                if outcome not in entry.state.all_outcomes:
                    raise ValidationError(f"{child}: transition for '{outcome}', which is not an outcome of the state")
            for outcome in self.leaving(label):
                target = self.target(label, outcome)
                if target in self.states or target in self.all_outcomes:
                    continue
                if outcome in entry.transitions:
                    raise ValidationError(f"{child}: transition '{outcome}' -> unknown target '{target}'")
                raise ValidationError(f"{child}: outcome '{outcome}' is not mapped")
        check_children(path, self.input_keys, self.output_keys, self.states)

    def run_children(self, scope: UserData, ctx: Context) -> str:
        """Follow transitions from the start state; a preempt between two states ends the machine."""
        label = self.start_label
        while True:
            if ctx.preempt_requested:
                return PREEMPTED
            entry = self.states[label]
            outcome = run_state(entry.state, scope, entry.remapping, ctx.child(label))
            label = self.target(label, outcome)
            if label not in self.states:
                return label

