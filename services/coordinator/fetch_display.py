"""How `srs fetch` shows a task: the calls as they happen (skill, call, what for, sim time) under the state
running now, and the final summary of the result."""

from __future__ import annotations

from rich.console import Group, RenderableType
from rich.spinner import Spinner
from rich.table import Table
from rich.text import Text

from shared.messages.coordinator import FetchResult, StepRecord
from shared.messages.grounding import GRASP_TYPES, GraspReply

SHOWN_STEPS = 30


def skill_of(path: str) -> str:
    """The plan action (or set-up state) a state path belongs to, e.g. "search(MilkBox0)"."""
    parts = path.split("/")
    return parts[parts.index("STEPS") + 1] if "STEPS" in parts[:-1] else parts[-1]


def live_view(task_id: str, steps: list[StepRecord], active: str, state: str) -> RenderableType:
    """The steps so far (the last SHOWN_STEPS) and a spinner on the state running now."""
    table = Table(title=f"task {task_id}", expand=False)
    for column in ("#", "skill", "call", "detail", "Δt sim", "clock"):
        table.add_column(column, justify="right" if column in ("#", "Δt sim", "clock") else "left")
    for s in steps[-SHOWN_STEPS:]:
        mark = "" if s.ok else f" [red]✗ {s.reason}[/red]"
        clock = f"{s.sim_time:.1f} s" if s.sim_time is not None else ""
        table.add_row(str(s.index), skill_of(s.path), s.call, s.detail + mark, f"{s.duration_s:.1f} s" if s.duration_s else "", clock)
    line = f"{state}: {active or 'starting'} · {len(steps)} steps · sim {sum(s.duration_s for s in steps):.1f} s"
    return Group(table, Spinner("dots", f" {line}") if state.startswith(("queued", "running", "paused")) else Text(line))


def _grounding(g: GraspReply) -> str:
    """A grasp grounding: p*, the region's band and cut level, R(L) and α, and the grasp type it was built for
    (none named: the HDZ-g's, every type)."""
    built_for = f"; for {', '.join(g.open_types)}" if len(g.open_types) < len(GRASP_TYPES) else ""
    return (f"p* ({g.pose.x:.2f}, {g.pose.y:.2f}, {g.pose.yaw:.0f}°); band {g.band[0]:.2f}–{g.band[1]:.2f} m "
            f"around ({g.centre[0]:.2f}, {g.centre[1]:.2f}); c {g.c:.2f}, R(L) {g.RL:.2f}, α {g.alpha:.2f}{built_for}")


def summary(result: FetchResult) -> Table:
    """The result as a two-column table."""
    colour = {"succeeded": "green", "failed": "red", "preempted": "yellow", "interrupted": "yellow"}[result.outcome]
    table = Table(title=f"fetch {result.obj}: [{colour}]{result.outcome}[/{colour}]", show_header=False)
    table.add_column(style="bold")
    table.add_column()
    rows = [("reason", result.reason)] if result.reason else []
    rows += [
        ("scenario", result.scenario or "(as running)"),
        ("steps", str(result.steps)),
        ("sim time", f"{result.sim_time_s:.1f} s"),
        ("searched", ", ".join(result.workspaces) or "—"),
        ("scan poses", str(len(result.scan_poses))),
        ("found from", f"({result.found_from.x:.2f}, {result.found_from.y:.2f}, {result.found_from.yaw:.0f}°)" if result.found_from else "—"),
        ("detected at", f"({result.detected.x:.3f}, {result.detected.y:.3f}, {result.detected.z:.2f})" if result.detected else "—"),
    ]
    rows += [(f"grounding {i + 1}", _grounding(g)) for i, g in enumerate(result.groundings)]
    rows += [
        ("reach checks", ", ".join(f"{c.reach:.2f} ({'grasp' if c.grasp_here else 'below'} {c.threshold:.2f})" for c in result.reach_checks) or "—"),
        ("re-groundings", str(result.regroundings)),
        ("time to reach", f"{result.reach_time_s:.1f} s"),
        ("grasp", f"{result.grasp_type or '—'} ({result.grasp_attempts} attempt{'' if result.grasp_attempts == 1 else 's'})"),
        ("replans", str(result.replans)),
    ]
    if result.closest_person is not None:
        rows += [("people re-groundings", str(result.people_regroundings)),
                 ("closest person", f"{result.closest_person:.2f} m (edge to edge)")]
    for name, value in rows:
        table.add_row(name, value)
    return table
