"""`srs log picture FILE`: the top view of what Foxglove's 3D panel shows from a log, drawn with matplotlib from
the same messages: every foxglove.SceneUpdate entity in the map frame as it stands at a time (boxes, cylinders,
lines, filled triangles, arrows, labels), the robot's base from the map -> base_link transform, and the last
foxglove.PosesInFrame of each channel (the planned path and the driven trajectory)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.reader import make_reader

from shared.profile import load_profile

MAP = "map"
BASE_RADIUS = load_profile("sim").base_radius
"""The simulated robot's base, as the log's base_link is drawn."""
CLOSE_UP = 0.35
"""Half-width (m) of the close-up around p*."""


@dataclass
class SceneAt:
    """What the log shows at one time: entities by (topic, id), the base pose, and poses per channel."""

    entities: dict[tuple[str, str], dict[str, Any]] = field(default_factory=dict)
    base: tuple[float, float, float] | None = None
    poses: dict[str, list[tuple[float, float, float]]] = field(default_factory=dict)
    end_s: float = 0.0


def _yaw(q: dict[str, float]) -> float:
    return math.atan2(2 * (q["w"] * q["z"] + q["x"] * q["y"]), 1 - 2 * (q["y"] ** 2 + q["z"] ** 2))


def scene_at(path: Path, at_s: float | None = None) -> SceneAt:
    """Replay the log's Foxglove channels up to `at_s` seconds after its first message (default: its end)."""
    out = SceneAt()
    first: int | None = None
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            first = message.log_time if first is None else first
            t = (message.log_time - first) / 1e9
            if at_s is not None and t > at_s:
                break
            name = schema.name if schema else ""
            if not name.startswith("foxglove."):
                continue
            out.end_s = t
            msg = json.loads(message.data)
            if name == "foxglove.SceneUpdate":
                if any(d["type"] == 1 for d in msg["deletions"]):
                    out.entities = {k: v for k, v in out.entities.items() if k[0] != channel.topic}
                for d in msg["deletions"]:
                    out.entities.pop((channel.topic, d["id"]), None)
                for e in msg["entities"]:
                    out.entities[(channel.topic, e["id"])] = e
            elif name == "foxglove.FrameTransforms":
                for tf in msg["transforms"]:
                    if tf["parent_frame_id"] == MAP and tf["child_frame_id"].endswith("base_link"):
                        out.base = (tf["translation"]["x"], tf["translation"]["y"], _yaw(tf["rotation"]))
            elif name == "foxglove.PosesInFrame" and msg["frame_id"] == MAP:
                out.poses[channel.topic] = [(p["position"]["x"], p["position"]["y"], _yaw(p["orientation"])) for p in msg["poses"]]
    return out


def _rgba(c: dict[str, float]) -> tuple[float, float, float, float]:
    return (c["r"], c["g"], c["b"], c["a"])


def draw(scene: SceneAt, out: Path, title: str) -> None:
    """Draw the top view into a PNG at `out`, with a close-up of p* and the region R* when a grounding is shown."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(11, 8))
    _draw_into(ax, scene)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    p_star = next((e["arrows"][0]["pose"]["position"] for (_, eid), e in scene.entities.items() if eid == "p_star" and e["arrows"]), None)
    if p_star is not None:
        inset = ax.inset_axes((0.36, 0.03, 0.3, 0.3), zorder=10)
        _draw_into(inset, scene)
        inset.set_xlim(p_star["x"] - CLOSE_UP, p_star["x"] + CLOSE_UP)
        inset.set_ylim(p_star["y"] - CLOSE_UP, p_star["y"] + CLOSE_UP)
        inset.set_aspect("equal")
        inset.set_title("close-up: p* and R*", fontsize=8)
        inset.tick_params(labelsize=6)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def _draw_into(ax: Any, scene: SceneAt) -> None:
    """Every map-frame entity, the paths and the robot's base onto `ax`."""
    from matplotlib.patches import Circle, Polygon

    for e in sorted(scene.entities.values(), key=lambda e: e.get("cubes") == []):
        if e["frame_id"] != MAP:
            continue
        for c in e["cubes"]:
            p, s, yaw = c["pose"]["position"], c["size"], _yaw(c["pose"]["orientation"])
            cs, sn = math.cos(yaw), math.sin(yaw)
            corners = [(p["x"] + cs * u - sn * v, p["y"] + sn * u + cs * v)
                       for u, v in ((-s["x"] / 2, -s["y"] / 2), (s["x"] / 2, -s["y"] / 2), (s["x"] / 2, s["y"] / 2), (-s["x"] / 2, s["y"] / 2))]
            ax.add_patch(Polygon(corners, closed=True, facecolor=_rgba(c["color"]), edgecolor="k", lw=0.5, zorder=1))
        for c in e["cylinders"]:
            p = c["pose"]["position"]
            ax.add_patch(Circle((p["x"], p["y"]), c["size"]["x"] / 2, facecolor=_rgba(c["color"]), edgecolor="k", lw=0.5, zorder=2))
        for tri in e["triangles"]:
            pts = [(q["x"], q["y"]) for q in tri["points"]]
            for k in range(0, len(pts) - 2, 3):
                ax.add_patch(Polygon(pts[k:k + 3], closed=True, facecolor=_rgba(tri["color"]), edgecolor="none", zorder=3))
        for line in e["lines"]:
            xs, ys = [q["x"] for q in line["points"]], [q["y"] for q in line["points"]]
            if line["type"] == 1 and xs:
                xs, ys = [*xs, xs[0]], [*ys, ys[0]]
            ax.plot(xs, ys, color=_rgba(line["color"]), lw=1.0, zorder=4)
        for a in e["arrows"]:
            p, yaw, n = a["pose"]["position"], _yaw(a["pose"]["orientation"]), a["shaft_length"] + a["head_length"]
            ax.arrow(p["x"], p["y"], n * math.cos(yaw), n * math.sin(yaw), width=0.02, head_width=0.1, color=_rgba(a["color"]), zorder=6,
                     length_includes_head=True)
        for t in e["texts"]:
            p = t["pose"]["position"]
            label = t["text"] + next((f" {kv['value']} m" for kv in e["metadata"] if kv["key"] == "height"), "")
            ax.annotate(label, (p["x"], p["y"]), fontsize=7, ha="center", zorder=7)
    styles = {"path": ("tab:blue", "--", "planned path"), "trajectory": ("black", "-", "driven trajectory")}
    for topic, poses in scene.poses.items():
        color, style, label = styles.get(topic.rsplit("/", 1)[-1], ("grey", ":", topic))
        if poses:
            ax.plot([q[0] for q in poses], [q[1] for q in poses], style, color=color, lw=1.5, label=label, zorder=5)
    if scene.base is not None:
        x, y, yaw = scene.base
        ax.add_patch(Circle((x, y), BASE_RADIUS, facecolor=(0.3, 0.3, 0.35, 0.35), edgecolor="k", zorder=8, label="robot (base_link)"))
        ax.arrow(x, y, 0.45 * math.cos(yaw), 0.45 * math.sin(yaw), width=0.03, color="orange", zorder=9)
