"""One picture per experiment, after thesis Figs 6.12 to 6.18: the map and its furniture, the search poses, the
grounded region and p*, and the trajectories of the region run and of the exact-pose run."""

from __future__ import annotations

import math
from pathlib import Path

from harness.experiments.mission import ExperimentRun
from shared.environment import load_environment, load_scenario
from shared.geometry import Pose2D

ARROW = 0.3
ZOOM = 1.0
"""Half-width (m) of the close-up around the object: the ring, the search pose and some furniture."""


def _headings(ax, poses: list[Pose2D], colour: str, label: str, size: float) -> None:
    """Poses as dots with heading arrows."""
    xs, ys = [p.x for p in poses], [p.y for p in poses]
    us = [ARROW * math.cos(math.radians(p.yaw)) for p in poses]
    vs = [ARROW * math.sin(math.radians(p.yaw)) for p in poses]
    ax.quiver(xs, ys, us, vs, color=colour, angles="xy", scale_units="xy", scale=1, width=0.004, zorder=7)
    ax.plot(xs, ys, "o", color=colour, markersize=size, label=label, zorder=7)


def _trajectory(ax, paths: list[list[tuple[float, float]]], style: str, colour: str, label: str) -> None:
    """The driven paths, one line."""
    points = [pt for path in paths for pt in path]
    if points:
        ax.plot([p[0] for p in points], [p[1] for p in points], style, color=colour, lw=1.6, label=label, zorder=6)


def _scene(ax, run: ExperimentRun) -> None:
    """Map, furniture, region, poses and trajectories of one experiment on one set of axes."""
    from matplotlib.patches import Circle, Polygon

    exp, result = run.experiment, run.region.result
    scenario = load_scenario(exp.scenario)
    env = load_environment(scenario.env)
    for w in env.walls:
        ax.plot([w.a[0], w.b[0]], [w.a[1], w.b[1]], color="black", lw=2.5, zorder=3)
    for f in env.furniture:
        ax.add_patch(Polygon(f.box().corners(), closed=True, facecolor="0.8", edgecolor="0.3", zorder=3))
        ax.text(f.x, f.y, f.name, ha="center", va="center", fontsize=6, zorder=4, clip_on=True)
    for c in env.cylinders:
        ax.add_patch(Circle((c.x, c.y), c.r, facecolor="0.7", edgecolor="0.3", zorder=3))
    if result.groundings:
        g = result.groundings[0]
        for k, polygon in enumerate(g.region.coordinates):
            ax.add_patch(Polygon(polygon[0], closed=True, facecolor="red", edgecolor="darkred", alpha=0.6, zorder=5,
                                 label="grounded region R*" if k == 0 else None))
        _headings(ax, [g.pose], "red", "p*", 5)
    if result.scan_poses:
        _headings(ax, result.scan_poses, "tab:blue", "search poses", 4)
    if result.found_from is not None:
        _headings(ax, [result.found_from], "navy", "search pose used", 7)
    _trajectory(ax, run.region.trace.paths, "-", "tab:green", "trajectory, region approach")
    _trajectory(ax, run.pose.trace.paths, "--", "tab:orange", "trajectory, exact-pose approach")
    _headings(ax, [scenario.robot], "tab:purple", "start", 6)
    target = next(o for o in scenario.truth if o.name == exp.obj)
    ax.plot([target.x], [target.y], "*", color="gold", markeredgecolor="black", markersize=14, label=exp.obj, zorder=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_experiment(run: ExperimentRun, output: Path) -> None:
    """Draw the experiment into the PNG `output`: the whole map, and beside it the region around the object."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    exp = run.experiment
    target = next(o for o in load_scenario(exp.scenario).truth if o.name == exp.obj)
    fig, (whole, near) = plt.subplots(1, 2, figsize=(15, 6.5), dpi=110, gridspec_kw={"width_ratios": [1.7, 1]})
    for ax in (whole, near):
        _scene(ax, run)
    near.set_xlim(target.x - ZOOM, target.x + ZOOM)
    near.set_ylim(target.y - ZOOM, target.y + ZOOM)
    whole.set_title(f"search poses and trajectory (thesis Fig. {exp.figures[0]})", fontsize=9)
    near.set_title(f"grounded region around {exp.obj} (thesis Fig. {exp.figures[1]})", fontsize=9)
    near.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=7)
    fig.suptitle(f"experiment {exp.number}: {exp.obj} on {target.parent} ({exp.scenario}); time to reach: "
                 f"region {run.region.result.reach_time_s:.1f} s, exact pose {run.pose.result.reach_time_s:.1f} s", fontsize=10)
    fig.tight_layout()
    fig.savefig(output)
    plt.close(fig)
