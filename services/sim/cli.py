"""`srs frs build` (the simulated robot's FRS, thesis Ch. 3), `srs frs types` (its per-type rings from the grasp
motion) and `srs bench sim`."""

from __future__ import annotations

from pathlib import Path

import click


@click.group()
def frs() -> None:
    """The simulated robot's Fuzzy Reachability Space."""


@frs.command()
@click.option("--resolution", default=0.025, show_default=True, help="grid cell size (m)")
@click.option("--z-min", default=0.3, show_default=True, help="lowest object altitude tried (m)")
@click.option("--z-max", default=1.5, show_default=True, help="highest object altitude tried (m)")
@click.option("--z-step", default=0.05, show_default=True, help="altitude step (m)")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None, help="profile file [default: shared/profiles/sim.json]")
@click.option("--plots", type=click.Path(file_okay=False, path_type=Path), default=Path("var/frs"), show_default=True, help="folder for the pictures")
def build(resolution: float, z_min: float, z_max: float, z_step: float, out: Path | None, plots: Path) -> None:
    """Run the Ch. 3 grasping simulation, fit the profile, write it and plot workspaces and HDZ-g."""
    import msgspec
    from rich.progress import Progress

    from services.sim.frs import SIM_PROFILE, BuildGrid, build_altitudes, fit_profile
    from services.sim.frs_motion import distances, with_motion_rings
    from services.sim.frs_plot import plot_all

    grid = BuildGrid(resolution=resolution)
    altitudes = [round(z_min + k * z_step, 4) for k in range(int(round((z_max - z_min) / z_step)) + 1)]
    xs, ys = grid.axes()
    with Progress() as progress:
        task = progress.add_task("grasping at grid cells", total=len(altitudes) * xs.size * ys.size)
        results = build_altitudes(altitudes, grid, lambda: progress.advance(task))
        moving = progress.add_task("grasp motions along the working direction", total=len(altitudes) * distances().size)
        profile = with_motion_rings(fit_profile(results, resolution=resolution), altitudes, lambda: progress.advance(moving))
    out = out or SIM_PROFILE
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(msgspec.json.format(msgspec.json.encode(profile), indent=1) + b"\n")
    pictures = plot_all(results, grid, plots)
    for layer in profile.layers:
        ring = f"r_c {layer.r_c:.3f}, plateau ±{layer.plateau:.3f}, support ±{layer.support:.3f}" if layer.reachable else "unreachable"
        click.echo(f"{layer.name}: {ring}")
    click.echo(f"orientation tolerance {profile.orientation_tolerance_deg:g} deg, working direction {profile.working_direction_deg:g} deg")
    click.echo(f"wrote {out} and {len(pictures)} pictures in {plots}")


@frs.command()
@click.option("--z-min", default=0.3, show_default=True, help="lowest object altitude tried (m)")
@click.option("--z-max", default=1.5, show_default=True, help="highest object altitude tried (m)")
@click.option("--z-step", default=0.05, show_default=True, help="altitude step (m)")
@click.option("--profile", "path", type=click.Path(dir_okay=False, path_type=Path), default=None, help="profile file [default: shared/profiles/sim.json]")
def types(z_min: float, z_max: float, z_step: float, path: Path | None) -> None:
    """Re-read each grasp type's ring off the grasp motion (pre-grasp, approach, lift, retreat), keeping the HDZ-g."""
    import msgspec
    from rich.progress import Progress

    from services.sim.frs import SIM_PROFILE, load_sim_profile
    from services.sim.frs_motion import distances, with_motion_rings

    path = path or SIM_PROFILE
    altitudes = [round(z_min + k * z_step, 4) for k in range(int(round((z_max - z_min) / z_step)) + 1)]
    with Progress() as progress:
        task = progress.add_task("grasp motions along the working direction", total=len(altitudes) * distances().size)
        profile = with_motion_rings(load_sim_profile(path), altitudes, lambda: progress.advance(task))
    path.write_bytes(msgspec.json.format(msgspec.json.encode(profile), indent=1) + b"\n")
    for layer in profile.layers:
        rings = ", ".join(f"{r.grasp_type} {r.r_c - r.support:.3f}-{r.r_c + r.support:.3f}" for r in layer.grasp_types)
        click.echo(f"{layer.name}: {rings or '-'}")
    click.echo(f"wrote {path}")


@click.command("sim")
@click.option("--samples", default=200, show_default=True, help="grasp checks and path plans to time")
@click.option("--runs", default=10, show_default=True, help="full navigate-detect-grasp sequences")
def bench_sim(samples: int, runs: int) -> None:
    """Grasp check and path planning latency in the kitchen; simulated over wall time of a full sequence."""
    from services.sim.bench import run
    from shared.bench import emit

    emit("sim", run(samples, runs))


commands: list[click.Command] = [frs]
benches: list[click.Command] = [bench_sim]
