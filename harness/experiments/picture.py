"""One picture per experiment, after thesis Figs 6.12 to 6.18: the map and its furniture, the search poses, the
grounded region and p*, and the trajectories of the region run and of the exact-pose run."""

from __future__ import annotations

import math
from pathlib import Path

from harness.experiments.mission import ExperimentRun
from shared.environment import load_environment, load_scenario
from shared.geometry import Pose2D

ARROW = 0.3
MARGIN = 0.35
"""Room (m) left around what the close-up frames: the region, p*, the search pose used and the object."""
MIN_HALF = 0.6
"""The close-up shows at least this half-width (m), so the furniture around stays recognisable."""
INSET_BELOW = 0.1
"""A region thinner than this fraction of the close-up also gets a magnified panel of its own, around p*."""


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
        top = max(y for _, y in f.box().corners())
        ax.text(f.x, top + 0.05, f.name, ha="center", va="bottom", fontsize=6, zorder=9, clip_on=True,
                bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none", "alpha": 0.75})
    for c in env.cylinders:
        ax.add_patch(Circle((c.x, c.y), c.r, facecolor="0.7", edgecolor="0.3", zorder=3))
    if result.groundings:
        g = result.groundings[0]
        for k, polygon in enumerate(g.region.coordinates()):
            ax.add_patch(Polygon(polygon[0], closed=True, facecolor="red", edgecolor="darkred", alpha=0.6, lw=1.5,
                                 zorder=5, label="grounded region R*" if k == 0 else None))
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


def _bounds(points: list[tuple[float, float]], margin: float, min_half: float) -> tuple[float, float, float, float]:
    """A square frame (x0, x1, y0, y1) around `points` with `margin`, at least `min_half` each side of its centre."""
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    half = max(min_half, (max(xs) - min(xs)) / 2 + margin, (max(ys) - min(ys)) / 2 + margin)
    return cx - half, cx + half, cy - half, cy + half


def _thickness(run: ExperimentRun) -> float | None:
    """The grounded region's mean thickness (m), 2 area / perimeter (exact for a thin strip); None without one."""
    import shapely

    if not run.region.result.groundings:
        return None
    coords = run.region.result.groundings[0].region.coordinates()
    region = shapely.MultiPolygon([shapely.Polygon(p[0], p[1:]) for p in coords])
    return 2.0 * region.area / region.length if region.length > 0 else None


def _framed(run: ExperimentRun) -> list[tuple[float, float]]:
    """What the close-up must show whole: the region, p*, the search pose used and the object."""
    exp, result = run.experiment, run.region.result
    target = next(o for o in load_scenario(exp.scenario).truth if o.name == exp.obj)
    points = [(target.x, target.y)]
    poses = [result.found_from] if result.found_from is not None else []
    if result.groundings:
        g = result.groundings[0]
        points += [(x, y) for polygon in g.region.coordinates() for x, y in polygon[0]]
        poses.append(g.pose)
    for p in poses:  # each pose with the tip of its heading arrow
        points += [(p.x, p.y), (p.x + ARROW * math.cos(math.radians(p.yaw)), p.y + ARROW * math.sin(math.radians(p.yaw)))]
    return points


def draw_experiment(run: ExperimentRun, output: Path) -> None:
    """Draw the experiment into the PNG `output`: the whole map, and beside it the region around the object."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    exp = run.experiment
    target = next(o for o in load_scenario(exp.scenario).truth if o.name == exp.obj)
    thickness = _thickness(run)
    detailed = thickness is not None and thickness < INSET_BELOW * 2 * MIN_HALF
    widths = [1.7, 1, 0.8] if detailed else [1.7, 1]
    fig, axes = plt.subplots(1, len(widths), figsize=(6.5 + 5 * len(widths), 7), dpi=110,
                             gridspec_kw={"width_ratios": widths})
    whole, near = axes[0], axes[1]
    for ax in axes:
        _scene(ax, run)
    x0, x1, y0, y1 = _bounds(_framed(run), MARGIN, MIN_HALF)
    near.set_xlim(x0, x1)
    near.set_ylim(y0, y1)
    whole.set_title(f"search poses and trajectory (thesis Fig. {exp.figures[0]})", fontsize=9)
    near.set_title(f"grounded region around {exp.obj} (thesis Fig. {exp.figures[1]})", fontsize=9)
    if detailed:
        assert thickness is not None
        g = run.region.result.groundings[0]
        half = max(3.0 * thickness, 0.02)
        detail = axes[2]
        detail.set_xlim(g.pose.x - half, g.pose.x + half)
        detail.set_ylim(g.pose.y - half, g.pose.y + half)
        detail.set_title(f"R* around p*, magnified: {thickness * 100:.1f} cm thick", fontsize=9)
        detail.xaxis.set_major_locator(MaxNLocator(4))
        detail.yaxis.set_major_locator(MaxNLocator(5))
        near.indicate_inset_zoom(detail, edgecolor="0.3")
    handles, labels = near.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=8, frameon=False)
    fig.suptitle(f"experiment {exp.number}: {exp.obj} on {target.parent} ({exp.scenario}); time to reach: "
                 f"region {run.region.result.reach_time_s:.1f} s, exact pose {run.pose.result.reach_time_s:.1f} s", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(output)
    plt.close(fig)
