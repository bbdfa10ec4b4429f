"""Graphviz dot rendering of any state, with nested containers drawn as clusters."""

from __future__ import annotations

import json
from collections.abc import Iterable

from .concurrence import Concurrence
from .iterator import Iterator
from .machine import StateMachine
from .state import State

_CLUSTERED = (StateMachine, Concurrence, Iterator)

def to_dot(state: State, label: str = "ROOT") -> str:
    """Render `state` (usually a machine) as a dot digraph; edges are labelled with outcomes."""
    lines = ["digraph statemachine {", "  compound=true;", "  node [shape=box, style=rounded];"]
    graph = _Graph(lines)
    graph.render(state, label, state.outcomes)
    lines.append("}")
    return "\n".join(lines) + "\n"


def _quote(text: str) -> str:
    """A dot string literal."""
    return json.dumps(text, ensure_ascii=False)


def _name(path: str) -> str:
    """The last label of a path."""
    return path.rsplit("/", 1)[-1]


class _Graph:
    """Accumulates dot lines; `render` returns the node id edges into a state should point at."""

    def __init__(self, lines: list[str]) -> None:
        """Write into `lines`."""
        self.lines = lines

    def render(self, state: State, path: str, exits: Iterable[str]) -> str:
        """Draw `state` at `path`, with exit nodes for `exits` if it is a container; return its entry node."""
        if isinstance(state, StateMachine):
            return self._machine(state, path, exits)
        if isinstance(state, Concurrence):
            return self._concurrence(state, path, exits)
        if isinstance(state, Iterator):
            return self._iterator(state, path, exits)
        self.lines.append(f"  {_quote(path)} [label={_quote(_name(path))}];")
        return path

    def edge(self, source: str, target: str, label: str, attributes: str = "") -> None:
        """Draw an edge labelled with an outcome."""
        self.lines.append(f"  {_quote(source)} -> {_quote(target)} [label={_quote(label)}{attributes}];")

    def _open_cluster(self, path: str, kind: str, outcomes: Iterable[str]) -> None:
        """Start a cluster for a container and draw its outcome nodes."""
        self.lines.append(f"  subgraph {_quote('cluster_' + path)} {{")
        self.lines.append(f"  label={_quote(f'{_name(path)} ({kind})')};")
        for outcome in dict.fromkeys(outcomes):
            self.lines.append(f"  {_quote(_exit_node(path, outcome))} [label={_quote(outcome)}, shape=doublecircle];")

    def _machine(self, machine: StateMachine, path: str, exits: Iterable[str]) -> str:
        """Draw a machine: children, their transitions, and a start marker."""
        targets = {machine.target(label, outcome) for label in machine.states for outcome in machine.leaving(label)}
        ends = sorted(targets - set(machine.states))
        self._open_cluster(path, type(machine).__name__, [*machine.outcomes, *exits, *ends])
        entries = {
            label: self.render(entry.state, f"{path}/{label}", machine.leaving(label))
            for label, entry in machine.states.items()
        }
        start = f"{path}:start"
        self.lines.append(f"  {_quote(start)} [shape=point];")
        self.lines.append(f"  {_quote(start)} -> {_quote(entries[machine.start_label])};")
        for label, entry in machine.states.items():
            for outcome in machine.leaving(label):
                target = machine.target(label, outcome)
                destination = entries[target] if target in machine.states else _exit_node(path, target)
                self.edge(_exit_of(entry.state, f"{path}/{label}", outcome), destination, outcome)
        self.lines.append("  }")
        return entries[machine.start_label]

    def _concurrence(self, concurrence: Concurrence, path: str, exits: Iterable[str]) -> str:
        """Draw a concurrence: children side by side, outcome-map edges into its outcome nodes."""
        self._open_cluster(path, "Concurrence", [*concurrence.outcomes, *exits, *concurrence.outcome_map])
        entries = [
            self.render(child.state, f"{path}/{label}", [*child.state.outcomes, *_expected_of(concurrence, label)])
            for label, child in concurrence.children.items()
        ]
        for outcome, conditions in concurrence.outcome_map.items():
            for label, child_outcome in conditions.items():
                child = concurrence.children[label].state
                source = _exit_of(child, f"{path}/{label}", child_outcome)
                self.edge(source, _exit_node(path, outcome), child_outcome, ", style=dashed")
        self.lines.append("  }")
        return entries[0]

    def _iterator(self, iterator: Iterator, path: str, exits: Iterable[str]) -> str:
        """Draw an iterator: a next-item node, the body, its continue loop and its breaks."""
        breaks = [outcome for outcome in iterator.body.outcomes if outcome not in iterator.continue_outcomes]
        self._open_cluster(path, "Iterator", [*iterator.outcomes, *exits, *breaks])
        following = f"{path}:next"
        self.lines.append(f"  {_quote(following)} [label={_quote('next ' + iterator.items_key)}, shape=diamond];")
        body_path = f"{path}/{iterator.body_label}"
        body = self.render(iterator.body, body_path, iterator.body.outcomes)
        self.edge(following, body, iterator.item_key)
        self.edge(following, _exit_node(path, iterator.exhausted_outcome), iterator.exhausted_outcome)
        for outcome in iterator.body.outcomes:
            target = following if outcome in iterator.continue_outcomes else _exit_node(path, outcome)
            self.edge(_exit_of(iterator.body, body_path, outcome), target, outcome)
        self.lines.append("  }")
        return following


def _exit_node(path: str, outcome: str) -> str:
    """The id of the node standing for outcome `outcome` of the container at `path`."""
    return f"{path}:{outcome}"


def _expected_of(concurrence: Concurrence, label: str) -> list[str]:
    """The outcomes of child `label` that the concurrence's outcome map tests for."""
    return [conditions[label] for conditions in concurrence.outcome_map.values() if label in conditions]


def _exit_of(state: State, path: str, outcome: str) -> str:
    """Where an edge for `outcome` of `state` starts: the leaf itself or the container's outcome node."""
    return _exit_node(path, outcome) if isinstance(state, _CLUSTERED) else path

