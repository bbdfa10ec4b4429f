"""Iterator: runs one body state per item of a userdata list until the body breaks out."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from .context import Context
from .errors import ValidationError
from .runner import run_state
from .state import Child, Container, State
from .userdata import UserData
from .validation import check_children


class Iterator(Container):
    """For each item of `ud[items_key]`, puts it in `item_key` and runs the body.

    A body outcome in `continue_outcomes` moves to the next item; any other ends the
    iterator with that outcome (a break); running out of items ends it with
    `exhausted_outcome`. An empty list is exhausted at once.
    """

    def __init__(
        self,
        outcomes: Iterable[str],
        items_key: str,
        item_key: str,
        body: State,
        continue_outcomes: Iterable[str] = ("continue",),
        exhausted_outcome: str = "exhausted",
        input_keys: Iterable[str] = (),
        output_keys: Iterable[str] = (),
        remapping: Mapping[str, str] | None = None,
        body_label: str = "BODY",
        timeout: float | None = None,
    ) -> None:
        """Declare the loop; `items_key` becomes an input key and `remapping` applies to the body."""
        super().__init__(outcomes, (items_key, *input_keys), output_keys, timeout)
        self.items_key = items_key
        self.item_key = item_key
        self.body = body
        self.continue_outcomes = frozenset(continue_outcomes)
        self.exhausted_outcome = exhausted_outcome
        self.remapping = dict(remapping or {})
        self.body_label = body_label

    def validate(self, path: str) -> None:
        """Check that every way out of the loop is an outcome of the iterator, and the body's keys."""
        if self.exhausted_outcome not in self.outcomes:
            raise ValidationError(f"{path}: exhausted outcome '{self.exhausted_outcome}' is not an outcome")
        body_path = f"{path}/{self.body_label}"
        unknown = sorted(set(self.continue_outcomes) - self.body.all_outcomes)
        if unknown:
            raise ValidationError(f"{body_path}: continue outcomes {unknown} are not outcomes of the body")
        for outcome in self.body.outcomes:
            if outcome not in self.continue_outcomes and outcome not in self.all_outcomes:
                raise ValidationError(f"{body_path}: outcome '{outcome}' neither continues nor is an iterator outcome")
        body = {self.body_label: Child(self.body, self.remapping)}
        check_children(path, (*self.input_keys, self.item_key), self.output_keys, body)

    def run_children(self, scope: UserData, ctx: Context) -> str:
        """Run the body once per item until it breaks out or the items run out."""
        for item in list(scope[self.items_key]):
            scope[self.item_key] = item
            outcome = run_state(self.body, scope, self.remapping, ctx.child(self.body_label))
            if outcome not in self.continue_outcomes:
                return outcome
        return self.exhausted_outcome
