"""`srs ground grasp|scan` (offline grounding), `srs plot grounding` and `srs bench grounding`.

Only click is imported here; the grounding code loads inside the commands so `srs --help` stays fast.
"""

from __future__ import annotations

import json
from pathlib import Path

import click


def _pose(text: str) -> tuple[float, float, float]:
    """Parse X,Y,YAW (YAW in degrees, optional)."""
    parts = [float(p) for p in text.split(",")]
    if len(parts) not in (2, 3):
        raise click.BadParameter(f"expected X,Y[,YAW], got {text!r}")
    return parts[0], parts[1], parts[2] if len(parts) == 3 else 0.0


def scene_options(fn):
    """The ways to give a scene: a file, a shipped map and object, or a shipped scenario and object."""
    fn = click.option("--robot", default="0,0,0", show_default=True, help="robot pose X,Y,YAW with --env")(fn)
    fn = click.option("--object", "obj", help="object name with --env or --scenario")(fn)
    fn = click.option("--scenario", help="shipped scenario (e.g. exp1): its map, belief, robot and errors")(fn)
    fn = click.option("--env", help="shipped map (e.g. ipa-kitchen), the data the KB loads")(fn)
    fn = click.option("--scene", type=click.Path(exists=True, dir_okay=False, path_type=Path), help="scene JSON file")(fn)
    return fn


def load_scene(scene: Path | None, env: str | None, scenario: str | None, obj: str | None, robot: str):
    """The GraspRequest the options describe."""
    from services.grounding.scene import environment_scene, read_scene, scenario_scene
    from shared.errors import DomainError
    from shared.geometry import Pose2D

    try:
        if scene is not None:
            return read_scene(scene)
        if (env is None) == (scenario is None):
            raise click.UsageError("give --scene FILE, or exactly one of --env and --scenario (with --object NAME)")
        if scenario is not None:
            return scenario_scene(scenario, obj)
        assert env is not None  # exactly one of the two was given
        return environment_scene(env, obj, Pose2D(*_pose(robot)))
    except (DomainError, ValueError) as exc:
        raise click.ClickException(str(exc)) from exc


def _run(answer, request):
    """Call a core answer, turning grounding errors into a CLI error with their code."""
    from shared.errors import DomainError

    try:
        return answer(request)
    except DomainError as exc:
        raise click.ClickException(f"{exc.code}: {exc}") from exc


@click.group()
def ground() -> None:
    """Offline grounding: the two grounding blocks without the backbone."""


@ground.command("grasp")
@scene_options
@click.option("--json", "as_json", is_flag=True, help="print the result as JSON")
def ground_grasp(scene, env, scenario, obj, robot, as_json: bool) -> None:
    """ground(near, base_region(grasp(Obj))): optimal base pose and region."""
    import msgspec

    from services.grounding.answers import answer_grasp

    reply = _run(answer_grasp, load_scene(scene, env, scenario, obj, robot))
    if as_json:
        click.echo(json.dumps(msgspec.to_builtins(reply)))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title="grasp grounding", show_header=False)
    p = reply.pose
    rows = [
        ("pose p*", f"({p.x:.3f}, {p.y:.3f}, {p.yaw:.1f}°)"),
        ("c = C~(p*) / c*", f"{reply.c:.3f} / {reply.c_star:.3f}"),
        ("R(L), alpha, branch", f"{reply.RL:.3f}, {reply.alpha:.3f}, {reply.branch}"),
        ("band around object", f"{reply.band[0]:.4f} < d < {reply.band[1]:.4f} m around {reply.centre}"),
        ("cut by", ", ".join(reply.bounded_by) or "nothing"),
        ("layer", reply.layer),
    ]
    for k, v in rows:
        table.add_row(k, v)
    Console().print(table)


@ground.command("scan")
@scene_options
@click.option("--parent", required=True, help="the furniture piece whose surface to scan")
@click.option("--json", "as_json", is_flag=True, help="print the result as JSON")
def ground_scan(scene, env, scenario, obj, robot, parent: str, as_json: bool) -> None:
    """ground(near, base_poses(search(workspace))): scan poses around --parent."""
    import msgspec

    from services.grounding.answers import answer_scan
    from shared.messages.grounding import ScanRequest

    s = load_scene(scene, env, scenario, obj, robot)
    req = ScanRequest(robot=s.robot, workspace=parent, furniture=s.furniture, cylinders=s.cylinders, walls=s.walls,
                      profile=s.profile)
    reply = _run(answer_scan, req)
    if as_json:
        click.echo(json.dumps(msgspec.to_builtins(reply)))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table("x", "y", "yaw", "verdict", title=f"scan poses for {parent}")
    for p in reply.poses:
        table.add_row(f"{p.x:.3f}", f"{p.y:.3f}", f"{p.yaw:.1f}", "[green]keep[/green]")
    for r in reply.rejected:
        table.add_row(f"{r.x:.3f}", f"{r.y:.3f}", f"{r.yaw:.1f}", f"[red]{r.reason}[/red]")
    Console().print(table)


@click.group()
def plot() -> None:
    """Pictures (PNG)."""


@plot.command("grounding")
@scene_options
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), default="grounding.png", show_default=True)
def plot_grounding(scene, env, scenario, obj, robot, output: Path) -> None:
    """Furniture, the FRS heat map, constraint contours, the region (red), p* and the robot."""
    from services.grounding.plot import draw_grounding

    draw_grounding(load_scene(scene, env, scenario, obj, robot), output)
    click.echo(f"wrote {output}")


@click.command("grounding")
@click.option("-n", "--samples", default=300, show_default=True, help="calls per in-process case")
@click.option("--zenoh-samples", default=300, show_default=True, help="calls per over-Zenoh case")
def bench_grounding(samples: int, zenoh_samples: int) -> None:
    """Grasp grounding latency in-process (kitchen, 50-obstacle room, growth 10/50/200) and over Zenoh."""
    from services.grounding.bench import run

    run(samples, zenoh_samples)


commands = [ground, plot]
benches = [bench_grounding]
