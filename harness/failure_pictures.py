"""One picture per failure category of `srs bench fetch` (one trial each), like the experiment pictures: the
furniture around the object, the clutter, the people's routes, the object and where the robot detected it, the
grounded goal (pose, and region for ours) and where the base truly ended, titled with the method, the phase and
the reason."""

from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path
from typing import Any

from harness.fetch_trials import Outcome, Trial, scene
from harness.hard_world import footprint
from shared.environment import Environment
from shared.geometry import Point2, Pose2D

ARROW = 0.25
FOOTPRINT = 0.3
"""Radius (m) of the base's footprint circle."""
MARGIN = 0.25
MIN_SPAN = 2.0
"""The view: everything the failure is about (object, clutter, goal, region, where the base ended, the detection)
framed whole with a margin (m), and at least this wide and high (m), so the furniture around shows too."""


def _pose(ax, pose: Pose2D, colour: str, label: str) -> None:
    """A base pose: its footprint circle and heading arrow."""
    from matplotlib.patches import Circle

    ax.add_patch(Circle((pose.x, pose.y), FOOTPRINT, facecolor="none", edgecolor=colour, lw=1.5, zorder=6, label=label))
    ax.arrow(pose.x, pose.y, ARROW * math.cos(math.radians(pose.yaw)), ARROW * math.sin(math.radians(pose.yaw)),
             color=colour, width=0.008, head_width=0.05, zorder=7, length_includes_head=True)


def draw_map(ax: Any, env: Environment, labels: bool = True) -> None:
    """A map's walls and furniture footprints (named) on matplotlib axes."""
    from matplotlib.patches import Polygon

    for w in env.walls:
        ax.plot([w.a[0], w.b[0]], [w.a[1], w.b[1]], color="black", lw=2.5, zorder=3)
    for f in env.furniture:
        corners = f.box().corners()
        ax.add_patch(Polygon(corners, closed=True, facecolor="0.85", edgecolor="0.3", zorder=2))
        if labels:  # above the box, never under what stands on it
            top = max(y for _, y in corners)
            ax.text(f.x, top + 0.02, f.name, ha="center", va="bottom", fontsize=7, color="0.3", zorder=2, clip_on=True)


def draw_failure(trial: Trial, outcome: Outcome, path: Path) -> Path:
    """Draw one failed trial of one method into `path` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    env = scene(trial.env).env
    title = [f"{outcome.method}, trial {trial.index} ({trial.env}): failed in {outcome.phase}", *textwrap.wrap(outcome.reason, 95)]
    fig, ax = plt.subplots(figsize=(6.4, 6.4 + 0.14 * len(title)))  # the whole reason above the map
    draw_map(ax, env)
    for k, c in enumerate(trial.clutter):
        ax.add_patch(Polygon(list(footprint(c).exterior.coords), closed=True, facecolor="tab:brown", edgecolor="black",
                             alpha=0.8, zorder=4, label="clutter" if k == 0 else None))
    for k, walker in enumerate(trial.people):
        xs, ys = zip(*Point2.pairs(walker.route), strict=True)
        ax.plot(xs, ys, "--", color="tab:purple", lw=1.2, zorder=4, label="people's routes" if k == 0 else None)
        ax.plot(xs[-1], ys[-1], "o", color="tab:purple", markersize=4, zorder=4)
    if outcome.region:
        ax.add_patch(Polygon(outcome.region, closed=True, facecolor="red", edgecolor="darkred", alpha=0.45, zorder=5, label="grounded region"))
    if outcome.goal is not None:
        _pose(ax, outcome.goal, "red", "grounded pose")
    if outcome.final is not None:
        _pose(ax, outcome.final, "tab:blue", "where the base ended")
    ax.add_patch(Polygon(list(footprint(trial.obj).exterior.coords), closed=True, facecolor="gold", edgecolor="black", zorder=6, label=trial.obj.name))
    if outcome.detected is not None:
        ax.plot(*outcome.detected, "x", color="black", markersize=8, zorder=8, label="detected at")
    (x0, x1), (y0, y1) = view(trial, outcome)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="best", fontsize=7, framealpha=0.85)
    ax.set_title("\n".join(title), fontsize=7.5, loc="left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def view(trial: Trial, outcome: Outcome) -> tuple[tuple[float, float], tuple[float, float]]:
    """The x and y limits that frame whole what a failure is about, square enough for an equal-aspect map."""
    xs, ys = [trial.obj.x], [trial.obj.y]
    for c in trial.clutter:
        cx, cy = footprint(c).exterior.xy
        xs += list(cx)
        ys += list(cy)
    for x, y in outcome.region + ((outcome.detected,) if outcome.detected is not None else ()):
        xs.append(x)
        ys.append(y)
    for pose in (outcome.goal, outcome.final):
        if pose is not None:
            xs += [pose.x - FOOTPRINT, pose.x + FOOTPRINT]
            ys += [pose.y - FOOTPRINT, pose.y + FOOTPRINT]
    span = max(MIN_SPAN, max(xs) - min(xs) + 2 * MARGIN, max(ys) - min(ys) + 2 * MARGIN)
    mx, my = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    return (mx - span / 2, mx + span / 2), (my - span / 2, my + span / 2)


def draw_failures(trials: list[Trial], outcomes: list[Outcome], folder: Path) -> list[Path]:
    """One picture per (method, failure phase), the first trial that failed that way; the files written."""
    by_index = {t.index: t for t in trials}
    first: dict[tuple[str, str], Outcome] = {}
    for o in sorted(outcomes, key=lambda o: o.trial):
        if not o.success:
            first.setdefault((o.method, o.phase), o)
    return [draw_failure(by_index[o.trial], o, folder / f"{method}-{re.sub(r'[^a-z0-9]+', '-', phase).strip('-')}.png")
            for (method, phase), o in sorted(first.items())]
