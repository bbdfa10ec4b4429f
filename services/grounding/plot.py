"""Picture of a grasp grounding, after the thesis's Figs 5.11-5.14 and 6.13: furniture, the FRS as a heat
map, constraint contours, the region R* in red, p* as an arrow and the robot."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely

from services.grounding.answers import answer_grasp
from services.grounding.frs import closeness
from services.grounding.obstacles import Obstacles
from shared.messages.grounding import GraspRequest
from shared.profile import load_profile

GRID = 220


def _arrow(ax, x: float, y: float, yaw: float, colour: str, label: str) -> None:
    """A pose as a dot with a heading arrow."""
    dx, dy = 0.25 * math.cos(math.radians(yaw)), 0.25 * math.sin(math.radians(yaw))
    ax.annotate("", (x + dx, y + dy), (x, y), arrowprops={"arrowstyle": "->", "color": colour, "lw": 2})
    ax.plot([x], [y], "o", color=colour, label=label, zorder=6)


def draw_grounding(req: GraspRequest, output: Path) -> None:
    """Ground `req` and draw the result into the PNG `output`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    reply = answer_grasp(req)
    profile = load_profile(req.profile)
    layer = profile.layer_at(reply.object.z)
    ox, oy = reply.object.x, reply.object.y
    reach = layer.r_c + layer.support + 0.5
    x0, x1 = min(ox - reach, req.robot.x - 0.4), max(ox + reach, req.robot.x + 0.4)
    y0, y1 = min(oy - reach, req.robot.y - 0.4), max(oy + reach, req.robot.y + 0.4)
    xs, ys = np.linspace(x0, x1, GRID), np.linspace(y0, y1, GRID)
    gx, gy = np.meshgrid(xs, ys)
    frs = np.vectorize(lambda d: closeness(d, layer))(np.hypot(gx - ox, gy - oy))
    obstacles = Obstacles(req.furniture, req.cylinders, req.walls)
    points = shapely.points(gx.ravel(), gy.ravel())
    if len(obstacles):
        gaps = shapely.distance(obstacles.cores[:, None], points[None, :]) - obstacles.radii[:, None]
        field = np.clip(gaps.min(axis=0) / layer.r_in, 0.0, 1.0).reshape(gx.shape)
    else:
        field = np.ones_like(gx)

    fig, ax = plt.subplots(figsize=(8, 8 * (y1 - y0) / (x1 - x0) + 0.6), dpi=120)
    heat = ax.pcolormesh(xs, ys, frs, cmap="Greens", shading="auto", vmin=0, vmax=1)
    fig.colorbar(heat, ax=ax, shrink=0.7, label="FRS reachability R (facing the object)")
    if len(obstacles):
        lines = ax.contour(xs, ys, field, levels=[0.25, 0.5, 0.75, 0.999], colors="tab:blue", linewidths=0.8)
        ax.clabel(lines, fmt=lambda v: f"C={v:.2f}", fontsize=7)
    for b in req.furniture:
        ax.add_patch(Polygon(b.corners(), closed=True, facecolor="0.75", edgecolor="0.2", zorder=3))
        ax.text(b.x, b.y, b.name, ha="center", va="center", fontsize=7, zorder=4, clip_on=True)
    for c in req.cylinders:
        ax.add_patch(Circle((c.x, c.y), c.r, facecolor="0.6", edgecolor="0.2", zorder=3))
    for w in req.walls:
        ax.plot([w.a[0], w.b[0]], [w.a[1], w.b[1]], color="black", lw=3, zorder=3)
    for poly in reply.region.coordinates():
        ax.add_patch(Polygon(poly[0], closed=True, facecolor="red", edgecolor="darkred", alpha=0.75, zorder=5))
    ax.plot([ox], [oy], "*", color="gold", markersize=14, markeredgecolor="black", label="object", zorder=6)
    _arrow(ax, reply.pose.x, reply.pose.y, reply.pose.yaw, "red", "p* (heading)")
    _arrow(ax, req.robot.x, req.robot.y, req.robot.yaw, "tab:purple", "robot")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        f"p* = ({reply.pose.x:.2f}, {reply.pose.y:.2f}, {reply.pose.yaw:.1f}°)   c = {reply.c:.2f}   "
        f"R(L) = {reply.RL:.2f}   α = {reply.alpha:.2f}   branch {reply.branch}\n"
        f"R* (red): {reply.band[0]:.3f} < d < {reply.band[1]:.3f} m, cut at C ≥ {reply.c:.2f}",
        fontsize=9,
    )
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(output)
    plt.close(fig)
