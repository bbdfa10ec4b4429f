"""The picture of `srs bench fleet`: for each fleet size, the map with every robot's track over the run (one
colour per robot), where the robots park, the objects fetched and the user's place, titled with the figures."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from harness.failure_pictures import draw_map
from harness.fetch_trials import scene
from services.sim.fleet import Track

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple")


def draw_fleets(env_name: str, runs: Mapping[str, tuple[dict, Sequence[Track]]], objects: Sequence[tuple[float, float]],
                user: tuple[float, float], path: Path) -> Path:
    """One panel per fleet size (its figures and its robots' tracks) into `path` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env = scene(env_name).env
    fig, axes = plt.subplots(1, len(runs), figsize=(5.2 * len(runs), 5.4), squeeze=False)
    for ax, (size, (figures, tracks)) in zip(axes[0], runs.items(), strict=True):
        draw_map(ax, env, labels=False)
        ax.scatter(*zip(*objects, strict=True), s=14, color="gold", edgecolor="black", zorder=5, label="objects")
        ax.plot(*user, "*", color="red", markersize=14, zorder=6, label="user")
        for k, track in enumerate(tracks):
            xs, ys = zip(*track.path, strict=True)
            colour = COLOURS[k % len(COLOURS)]
            ax.plot(xs, ys, color=colour, lw=0.8, alpha=0.7, zorder=4, label=f"{track.name}")
            ax.plot(xs[0], ys[0], "s", color=colour, markersize=7, markeredgecolor="black", zorder=6)
        ax.set_aspect("equal")
        ax.set_title(f"{size} robot{'s' if size != '1' else ''}: {figures['delivered']} of {figures['tasks']} delivered, "
                     f"{figures['tasks_per_sim_hour']:.1f}/h\nmean to deliver {figures['mean_time_to_deliver_s']:.0f} s, "
                     f"near misses {figures['near_misses']}, collisions {figures['collisions']}", fontsize=9)
        ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    fig.suptitle("srs bench fleet: each robot's track (squares: where it parks)", fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
