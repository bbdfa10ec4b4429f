"""`srs diagram`: a picture of the deployments, drawn from the registry (which host runs which service, which may
be replicated, which runs once for a fleet), so it changes when the registry does: one host; a robot and a server;
a fleet of robots sharing one server; several robots in one world on one host. Routers are meshed router to
router; every service is a client of its host's router."""

from __future__ import annotations

from pathlib import Path

from shared.launcher.deployment import instances
from shared.launcher.registry import RECORDER, ServiceSpec

HOST_COLOUR = {"robot": "#dbeafe", "server": "#fef3c7", "all": "#e5e7eb"}


def _names(specs: list[ServiceSpec], host: str) -> list[str]:
    """Service labels of one host, replicable ones marked ×N."""
    return [s.name + (" ×N" if s.stateless else "") for s in specs if host in ("all", s.host)]


def _host(ax, x: float, y: float, w: float, title: str, command: str, services: list[str],
          colour: str) -> tuple[float, float]:
    """A host box with its name, the command it runs, its router and services; returns the router's centre."""
    from matplotlib.patches import FancyBboxPatch

    h = 1.45 + 0.42 * len(services)
    ax.add_patch(FancyBboxPatch((x, y - h), w, h, boxstyle="round,pad=0.05", fc=colour, ec="#374151", lw=1.2))
    ax.text(x + w / 2, y - 0.22, title, ha="center", va="center", fontsize=10, weight="bold")
    ax.text(x + w / 2, y - 0.5, command, ha="center", va="center", fontsize=7.5, family="monospace", color="#374151")
    rx, ry = x + w / 2, y - 0.95
    ax.add_patch(FancyBboxPatch((rx - 0.9, ry - 0.17), 1.8, 0.34, boxstyle="round,pad=0.03", fc="#d1fae5", ec="#065f46"))
    ax.text(rx, ry, "Zenoh router", ha="center", va="center", fontsize=8.5)
    for i, name in enumerate(services):
        sy = ry - 0.5 - 0.42 * i
        ax.plot([rx, rx], [ry - 0.17, sy + 0.15], color="#9ca3af", lw=0.8, zorder=0)
        ax.add_patch(FancyBboxPatch((x + 0.25, sy - 0.15), w - 0.5, 0.3, boxstyle="round,pad=0.02", fc="white", ec="#6b7280"))
        ax.text(x + w / 2, sy, name, ha="center", va="center", fontsize=8)
    return rx, ry


def _link(ax, a: tuple[float, float], b: tuple[float, float], label: str) -> None:
    ax.annotate("", xy=b, xytext=a, arrowprops={"arrowstyle": "<->", "color": "#065f46", "lw": 1.6})
    ax.text((a[0] + b[0]) / 2, (a[1] + b[1]) / 2 - 0.3, label, ha="center", va="top", fontsize=7, color="#065f46",
            family="monospace")


def _fleet_names(specs: list[ServiceSpec], robots: tuple[str, ...]) -> list[str]:
    """The processes of `srs up --robots`: the server's services, one process for a one_for_fleet service (its
    robots' names listed), one per robot for the others."""
    out = []
    for inst in instances(specs, robots=robots):
        if inst.robots:
            out.append(f"{inst.spec.name}: {', '.join(inst.services)}")
        else:
            out.append(inst.label + (" ×N" if inst.spec.stateless else ""))
    return out


def draw(specs: list[ServiceSpec], output: Path) -> None:
    """Four panels side by side into `output` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    specs = [s for s in specs if s.name != RECORDER] + [next(s for s in specs if s.name == RECORDER)]
    fig, axes = plt.subplots(1, 4, figsize=(19, 6.4), gridspec_kw={"width_ratios": [1, 2.1, 2.2, 1.1]})
    one, two, fleet, world = axes
    _host(one, 0, 5, 3, "one host", "srs up", _names(specs, "all"), HOST_COLOUR["all"])
    one.set_title("One host", fontsize=12)

    robot = _host(two, 0, 5, 3, "robot", "srs up --role robot", _names(specs, "robot"), HOST_COLOUR["robot"])
    server = _host(two, 4.6, 5, 3, "server", "srs up --role server", _names(specs, "server"), HOST_COLOUR["server"])
    _link(two, (robot[0] + 0.9, robot[1]), (server[0] - 0.9, server[1]), "--peer-router")
    two.set_title("Robot + server: two routers, router to router", fontsize=12)

    server = _host(fleet, 4.4, 5, 3, "server", "srs up --role server", _names(specs, "server"), HOST_COLOUR["server"])
    for i, y in enumerate((5.1, 2.55, 0.0)):
        names = [f"{n}/r{i + 1}" for n in _names(specs, "robot")]
        r = _host(fleet, 0, y, 3, f"robot r{i + 1}", f"--role robot --robot r{i + 1}", names, HOST_COLOUR["robot"])
        _link(fleet, (r[0] + 0.9, r[1]), (server[0] - 0.9, server[1]), "")
    fleet.set_title("Fleet: robots share one server\n(keys carry the robot: srs/v1/sim/r1/...)", fontsize=12)
    _host(world, 0, 5, 3.3, "one host", "srs up --robots r1,r2", _fleet_names(specs, ("r1", "r2")), HOST_COLOUR["all"])
    world.set_title("Robots in one world\n(one sim serves every body)", fontsize=12)
    for ax, width in zip(axes, (3, 7.6, 7.4, 3.3), strict=True):
        ax.set_xlim(-0.3, width + 0.3)
        ax.set_ylim(-2.5, 5.9)
        ax.set_aspect("equal")
        ax.axis("off")
    fig.tight_layout()
    output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(output, dpi=110, bbox_inches="tight")
    plt.close(fig)
