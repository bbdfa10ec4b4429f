"""Sequence: a state machine whose states follow one another on a connector outcome."""

from __future__ import annotations

from collections.abc import Iterable

from .machine import StateMachine


class Sequence(StateMachine):
    """Each state's `connector_outcome` leads to the state added after it, unless mapped otherwise.

    The last state's connector outcome ends the sequence, so it must be a sequence outcome.
    """

    def __init__(
        self,
        outcomes: Iterable[str],
        connector_outcome: str,
        input_keys: Iterable[str] = (),
        output_keys: Iterable[str] = (),
        timeout: float | None = None,
    ) -> None:
        """Declare the sequence and the outcome that moves on to the next state."""
        super().__init__(outcomes, input_keys, output_keys, timeout=timeout)
        self.connector_outcome = connector_outcome

    def target(self, label: str, outcome: str) -> str:
        """The next state in order for an unmapped connector outcome, else what the machine would do."""
        labels = list(self.states)
        following = labels.index(label) + 1
        unmapped = outcome not in self.states[label].transitions
        if outcome == self.connector_outcome and unmapped and following < len(labels):
            return labels[following]
        return super().target(label, outcome)
