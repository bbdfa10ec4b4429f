"""Messages of the planner service: `plan` (the fetch task over the KB's facts) and `solve`
(any PDDL domain and problem given as text)."""

from __future__ import annotations

from typing import Literal

import msgspec

from shared.messages.kb import FactsReply

SearchName = Literal["astar", "gbfs"]
"""astar: A* with h_max, shortest plans; gbfs: greedy best-first with h_FF, fast."""


class PlanRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Plan `task` ("fetch") for `obj`; from `state` when given, else from the KB's current facts."""

    task: str
    obj: str
    state: FactsReply | None = None
    search: SearchName = "astar"
    time_limit_s: float = 5.0
    memory_limit_mb: float = 512.0


class FetchStep(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """One action of the sequence: PDDL name and arguments, the thesis's notation, and the mental
    (grounding) actions the coordinator must run for it, e.g.
    `ground(near, base_region(grasp(MilkBox0)))` for `move(base, near, MilkBox0)`."""

    name: str
    args: list[str]
    symbol: str
    mental: list[str] = []


class PlanReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The action sequence for the task; `workspace` is the candidate it searches ("" if none).
    No timings: replies are deterministic so that a log replays exactly (the recorder keeps the latency)."""

    task: str
    obj: str
    steps: list[FetchStep]
    workspace: str
    search: SearchName
    expanded: int


class SolveRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Solve a PDDL problem given as domain and problem text."""

    domain: str
    problem: str
    search: SearchName = "astar"
    time_limit_s: float = 10.0
    memory_limit_mb: float = 1024.0


class Step(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """One ground action: its name and arguments."""

    name: str
    args: list[str]


class SolveReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A validated plan and what finding it took."""

    steps: list[Step]
    search: SearchName
    expanded: int
    evaluated: int
    cost: int = 0
    """The plan's total-cost under the problem's metric, or its length when it has none."""
