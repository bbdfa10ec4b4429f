"""A task's journal: every call it made (its steps, with sim time), the findings its result reports, and the
events stream telling listeners about states entered and left, steps done and the task's state."""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from services.coordinator.outcomes import GRASP_ATTEMPTS, REGROUNDINGS, REPLANS
from services.coordinator.statemachine import Event
from shared.geometry import Point3D, Pose2D
from shared.messages.coordinator import (
    FetchResult,
    Outcome,
    StepRecord,
    TaskEvent,
    TaskState,
    TaskStatus,
)
from shared.messages.grounding import GraspReply, ReachReply


@dataclass
class Findings:
    """What the task learnt on the way, for its result; written by the task's own thread only."""

    workspaces: list[str] = field(default_factory=list)
    scan_poses: list[Pose2D] = field(default_factory=list)
    found_from: Pose2D | None = None
    detected: Point3D | None = None
    groundings: list[GraspReply] = field(default_factory=list)
    reach_checks: list[ReachReply] = field(default_factory=list)
    grasped_from: Pose2D | None = None
    reach_time_s: float = 0.0
    grasp_type: str = ""
    reason: str = ""
    people_regroundings: int = 0
    people_waited_s: float = 0.0
    """Sim seconds people kept the base from its grasp region (drives that ended "blocked"), and the last of them."""
    people_blocked_by: str = ""
    closest_person: float | None = None


class Journal:
    """Steps, findings and state of one task; publishes a TaskEvent for each change."""

    def __init__(self, task_id: str, obj: str, priority: int, publish: Callable[[TaskEvent], None]) -> None:
        self.task_id = task_id
        self.obj = obj
        self.priority = priority
        self.findings = Findings()
        self.state: TaskState = "running"
        self.active = ""
        self.result: FetchResult | None = None
        self._steps: list[StepRecord] = []
        self._publish = publish
        self._seq = 0
        self._lock = threading.Lock()
        self.resumes = 0
        self.interruption = ""
        """What last stopped the task under it, and after which step (TaskStatus.interrupted)."""
        self.persist: Callable[[], None] | None = None
        """Called after every step and change of the task's state (the durable journal saves the task there)."""

    def restore(self, status: TaskStatus, findings: Findings, seq: int) -> None:
        """Take up a task saved by an earlier coordinator: its steps, findings, resumes and event numbers."""
        with self._lock:
            self._steps, self._seq = list(status.steps), seq + 1  # the event after the last save may have gone out
        self.findings, self.active, self.resumes = findings, status.active, status.resumes
        self.interruption = status.interrupted

    @property
    def seq(self) -> int:
        """The number of the task's latest event."""
        with self._lock:
            return self._seq

    @property
    def last_step(self) -> StepRecord | None:
        """The latest call the task made, if any."""
        with self._lock:
            return self._steps[-1] if self._steps else None

    def where(self) -> str:
        """Where the task had got to, for the user: its last step."""
        last = self.last_step
        return f"after step {last.index} ({last.call}: {last.detail})" if last is not None else "before its first step"

    def interrupt(self, why: str, state: TaskState | None = None) -> None:
        """Note that `why` stopped the task under it here (and its new `state`, if any); saved and told."""
        self.interruption = f"{why} {self.where()}"
        if state is not None:
            self.state = state
        self._emit("task")

    def step(self, path: str, call: str, detail: str, reason: str, reply: Any) -> None:
        """Log one call: failed when `reason` is given; sim time read from the reply when it carries it."""
        if reason:
            self.findings.reason = f"{call}: {reason}"
        with self._lock:
            record = StepRecord(len(self._steps) + 1, path, call, detail, not reason, reason,
                                getattr(reply, "duration_s", 0.0), getattr(reply, "sim_time", None))
            self._steps.append(record)
        self._emit("step", path=path, step=record)

    def on_event(self, event: Event) -> None:
        """Introspection listener: follow the active state, keep the error text of an aborted state."""
        if event.kind == "enter":
            self.active = event.path
        elif event.error:
            self.findings.reason = f"{event.path}: {event.error.strip().splitlines()[-1]}"
        self._emit("enter" if event.kind == "enter" else "outcome", path=event.path, outcome=event.outcome or "")

    def fail(self, reason: str) -> None:
        """Give the reason the task cannot go on (a limit reached), replacing the last call's error."""
        self.findings.reason = reason

    def set_state(self, state: TaskState) -> None:
        """Record a change of the task's state (paused, running) and tell listeners."""
        self.state = state
        self._emit("task")

    def finish(self, outcome: Outcome, scenario: str, reason: str, counts: Mapping[str, int]) -> FetchResult:
        """Close the journal with the task's outcome and its counters (outcomes.COUNTERS) and return its result."""
        f = self.findings
        with self._lock:
            steps = list(self._steps)
        self.result = FetchResult(
            obj=self.obj, scenario=scenario, outcome=outcome, reason=(reason or f.reason) if outcome != "succeeded" else "",
            workspaces=f.workspaces, scan_poses=f.scan_poses, found_from=f.found_from, detected=f.detected,
            groundings=f.groundings, reach_checks=f.reach_checks, regroundings=counts[REGROUNDINGS],
            grasped_from=f.grasped_from, reach_time_s=f.reach_time_s, grasp_type=f.grasp_type,
            grasp_attempts=counts[GRASP_ATTEMPTS], replans=counts[REPLANS], steps=len(steps),
            sim_time_s=sum(s.duration_s for s in steps), people_regroundings=f.people_regroundings, closest_person=f.closest_person)
        self.state = outcome
        self._emit("task", result=self.result)
        return self.result

    def status(self) -> TaskStatus:
        """The task as it is now."""
        with self._lock:
            steps = list(self._steps)
        return TaskStatus(self.task_id, self.obj, self.priority, self.state, self.active, steps, self.result, self.resumes,
                          interrupted=self.interruption)

    def _emit(self, kind: str, **fields: Any) -> None:
        """Publish the next event of this task, in order; a step or a change of state is saved first (whoever
        hears of it can count on a restarted coordinator knowing it too)."""
        if kind in ("step", "task") and self.persist is not None:
            self.persist()
        with self._lock:
            self._seq += 1
            event = TaskEvent(self.task_id, self._seq, kind, self.state, **fields)  # type: ignore[arg-type]
            self._publish(event)
