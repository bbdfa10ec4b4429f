"""The coordinator's events as foxglove.Log lines (srs/v1/coordinator/viz/log), for Foxglove's Log panel."""

from __future__ import annotations

from shared.messages import foxglove as fg
from shared.messages.coordinator import TaskEvent


def event_log(event: TaskEvent, log_ns: int) -> fg.Log:
    """One event as a log line: states entered and left, calls made (a failed one a warning), the task's end."""
    level = fg.INFO
    if event.kind == "enter":
        text = f"enter {event.path}"
    elif event.kind == "outcome":
        text = f"{event.path} -> {event.outcome}"
    elif event.kind == "step" and event.step is not None:
        s = event.step
        text = f"{s.call}: {s.detail}" + ("" if s.ok else f" FAILED: {s.reason}")
        level = fg.INFO if s.ok else fg.WARNING
    else:
        text = f"task {event.state}" + (f": {event.result.reason}" if event.result is not None and event.result.reason else "")
        level = fg.ERROR if event.state == "failed" else fg.INFO
    return fg.Log(fg.Time.of(log_ns), level, text, f"coordinator/{event.task_id}", "", 0)
