"""Pictures of the FRS build: the four grasp-type workspaces and the HDZ-g per altitude (thesis Figs 3.5, 3.6)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.colors import ListedColormap

from services.sim.frs import AltitudeResult, BuildGrid
from services.sim.grasping import GRASP_TYPES

CELLS = ListedColormap(["#d9534f", "#5cb85c"])


def plot_altitude(result: AltitudeResult, grid: BuildGrid, path: Path) -> None:
    """One figure: the four workspaces and the HDZ-g (green reachable, red not), optimal location marked."""
    xs, ys = grid.axes()
    half = grid.resolution / 2
    extent = (ys[0] - half, ys[-1] + half, xs[0] - half, xs[-1] + half)
    fig, axes = plt.subplots(1, 5, figsize=(17, 4), sharey=True)
    panels = [(f"{t} grasp", result.workspaces[t]) for t in GRASP_TYPES] + [("HDZ-g", result.hdz)]
    for ax, (title, mask) in zip(axes, panels, strict=True):
        ax.imshow(mask.astype(int), cmap=CELLS, vmin=0, vmax=1, origin="lower", extent=extent, aspect="equal")
        ax.set_title(title)
        ax.set_xlabel("y (m)")
    if result.ring.optimal is not None:
        axes[-1].plot(result.ring.optimal[1], result.ring.optimal[0], "rx", markersize=12, markeredgewidth=3)
    axes[0].set_ylabel("x (m), base at the origin heading +x")
    fig.suptitle(f"object altitude {result.z:.2f} m" + (f": r_c {result.ring.r_c:.3f} m, support ±{result.ring.support:.3f} m" if result.ring.optimal else ": no HDZ-g"))
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def plot_all(results: list[AltitudeResult], grid: BuildGrid, folder: Path) -> list[Path]:
    """One picture per altitude in `folder`; returns the files written."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for res in results:
        path = folder / f"frs-z{res.z:.2f}.png"
        plot_altitude(res, grid, path)
        paths.append(path)
    return paths
