"""Backbone commands: `srs up`, `srs serve`, `srs status`, `srs log info|check|recover`, `srs bench rpc|record`."""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path
from typing import TYPE_CHECKING

import click

from shared.launcher.roles import ROLES, Role
from shared.secure.cli import SECURE_HELP
from shared.zenoh_cli import ZenohOptions, zenoh_options

if TYPE_CHECKING:
    from foxglove.websocket import ServerListener, WebSocketServer

# The compose file's one-shot task client: what `make demo` runs, against the compose set's router.
TASK_COMMAND: list[str] | None = ["srs", "demo", "--experiment", "2", "--connect", "tcp/router:7447"]
REGISTRY_HELP = "services.toml listing the services (default: the product's services/services.toml)"


def _registry_path(registry: str | None) -> Path:
    from shared.launcher.registry import DEFAULT_REGISTRY

    return Path(registry) if registry else DEFAULT_REGISTRY


ROLE_HELP = ("Which host this is when the robot and the server are two: `robot` runs the services whose registry "
             "host is robot (sim, coordinator), `server` the rest and the recorder; connect the two with --peer-router.")
ROBOT_HELP = ("This robot's name in a fleet: its own services (sim, coordinator) are sim/NAME, coordinator/NAME "
              "(keys srs/v1/sim/NAME/...), and call each other.")
REPLICAS_HELP = "Instances of stateless services, e.g. grounding-grasp=3,planner=2 (callers spread over them)."
ROBOTS_HELP = ("Several robots on this host in one simulated world, e.g. r1,r2: one sim process serves every robot's body "
               "(sim/r1, sim/r2, ...: keys srs/v1/sim/r1/...), one coordinator per robot (coordinator/r1, ...); each "
               "robot's navigation keeps clear of the others.")


@click.command()
@zenoh_options(connect=False, listen=True)
@click.option("--registry", default=None, help=REGISTRY_HELP)
@click.option("--data-root", default="var", show_default=True, help="Where logs and service state go.")
@click.option("--log", "log_file", default=None, help="MCAP file to record to (default var/logs/srs-<time>.mcap).")
@click.option("--ready-timeout", default=60.0, show_default=True, help="Seconds to wait for every service.")
@click.option("--once", is_flag=True, help="Stop as soon as every service is alive (a health check).")
@click.option("--role", type=click.Choice(ROLES), default="all", show_default=True, help=ROLE_HELP)
@click.option("--replicas", default="", metavar="NAME=N,...", help=REPLICAS_HELP)
@click.option("--secure", "secure_dir", metavar="DIR", default=None, type=click.Path(file_okay=False, path_type=Path),
              help=SECURE_HELP)
@click.option("--insecure", is_flag=True, help="Allow a non-loopback --listen without --secure (with a warning).")
@click.option("--robot", default=None, help=ROBOT_HELP)
@click.option("--robots", default="", metavar="NAME,...", help=ROBOTS_HELP)
def up(zenoh: ZenohOptions, registry: str | None, data_root: str, log_file: str | None, ready_timeout: float, once: bool,
       role: Role, replicas: str, secure_dir: Path | None, insecure: bool, robot: str | None, robots: str) -> None:
    """Start the Zenoh router and every service (plus the recorder), supervise them until Ctrl-C."""
    from shared.launcher.run import run_up
    from shared.secure.cli import check_exposure
    from shared.secure.profile import use_secure

    use_secure(secure_dir)
    check_exposure(zenoh.listen, insecure)
    _check_robot(robot)
    _check_robots(robots, robot, role)
    raise SystemExit(run_up(zenoh, _registry_path(registry), Path(data_root), log_file, ready_timeout, once, role, replicas,
                            robot, robots))


@click.command()
@click.argument("name")
@zenoh_options()
@click.option("--registry", default=None, help=REGISTRY_HELP)
@click.option("--data-root", default=lambda: os.environ.get("SRS_DATA", "var"), show_default="var", help="Root of service state.")
@click.option("--option", "options", multiple=True, metavar="KEY=VALUE", help="A service option (repeatable).")
@click.option("--connect-timeout", default=10.0, show_default=True, help="Seconds to keep retrying the router (-1: forever).")
@click.option("--instance", default=None, help="This replica's id among the service's instances (default: a random one).")
@click.option("--robot", default=None, help=ROBOT_HELP)
@click.option("--robots", default="", metavar="NAME,...",
              help="Serve NAME for each of these robots in this one process (a service the registry marks one_for_fleet: "
                   "the sim, their bodies in one world).")
def serve(name: str, zenoh: ZenohOptions, registry: str | None, data_root: str, options: tuple[str, ...], connect_timeout: float,
          instance: str | None, robot: str | None, robots: str) -> None:
    """Run one service NAME in this process (what the launcher and the compose file run)."""
    from shared.launcher.registry import find, load_registry
    from shared.launcher.serve import serve as run

    opts = {}
    for o in options:
        key, sep, value = o.partition("=")
        if not sep:
            raise click.BadParameter(f"{o!r} is not KEY=VALUE", param_hint="--option")
        opts[key] = value
    try:
        specs = load_registry(_registry_path(registry))
        spec = find(specs, name)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from exc
    _check_robot(robot)
    fleet = _check_robots(robots, robot)
    if fleet and not spec.one_for_fleet:
        raise click.UsageError(f"--robots: {name} runs one process per robot (--robot NAME); one process serves "
                               f"several robots only for {', '.join(s.name for s in specs if s.one_for_fleet) or 'none'}")
    run(spec, zenoh, opts, Path(data_root), int(connect_timeout * 1000) if connect_timeout >= 0 else -1, instance,
        robot, tuple(s.name for s in specs if s.host == "robot"), fleet)


def _check_robot(robot: str | None) -> None:
    """A robot name is one key chunk: letters, digits, - and _."""
    import re

    from shared.launcher.deployment import ROBOT_NAME

    if robot is not None and not re.fullmatch(ROBOT_NAME, robot):
        raise click.BadParameter(f"{robot!r} is not a robot name (letters, digits, - and _)", param_hint="--robot")


def _check_robots(robots: str, robot: str | None, role: Role = "all") -> tuple[str, ...]:
    """The names of --robots (none if not given); a usage error with --robot or on the server host."""
    from shared.errors import BadOptions
    from shared.launcher.deployment import parse_robots

    if not robots:
        return ()
    if robot is not None:
        raise click.UsageError("give --robot NAME (one robot) or --robots NAME,... (several in one world), not both")
    if role == "server":
        raise click.UsageError("--robots: the server host runs no robot's services (use it with --role robot or all)")
    try:
        return parse_robots(robots)
    except BadOptions as exc:
        raise click.BadParameter(str(exc).removeprefix("--robots: "), param_hint="--robots") from None


@click.command()
@zenoh_options()
@click.option("--registry", default=None, help=REGISTRY_HELP)
@click.option("--service", "services", multiple=True, metavar="NAME",
              help="Only these services are expected (repeatable): a container's health check.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def status(zenoh: ZenohOptions, registry: str | None, services: tuple[str, ...], as_json: bool) -> None:
    """Which services are alive: pid, uptime, restarts, and what the recorder lost; exit 1 if any expected is not."""
    from shared.launcher.registry import load_registry
    from shared.launcher.status import collect, render

    expected = list(services) or [s.name for s in load_registry(_registry_path(registry))]
    report = collect(zenoh, expected=expected)
    if as_json:
        click.echo(json.dumps(report, indent=2))
    else:
        render(report)
    raise SystemExit(1 if report["missing"] else 0)


@click.group()
def log() -> None:
    """Inspect and repair MCAP logs."""


@log.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def info(file: str, as_json: bool) -> None:
    """Channels, message counts, time range and per-method latency p50/p99 of a log."""
    from shared.recording.logfile import summarise
    from shared.recording.render import render_summary

    summary = summarise(Path(file))
    click.echo(json.dumps(summary, indent=2)) if as_json else render_summary(summary)


@log.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("--registry", default=None, help=REGISTRY_HELP)
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def traffic(file: str, registry: str | None, as_json: bool) -> None:
    """What crossed the robot-server link in a log: bytes per method called across hosts, records, publications."""
    from shared.launcher.registry import load_registry
    from shared.recording.render import render_traffic
    from shared.recording.traffic import link_traffic

    report = link_traffic(Path(file), load_registry(_registry_path(registry)))
    click.echo(json.dumps(report, indent=2)) if as_json else render_traffic(report)


@log.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", default="scene.png", show_default=True, help="PNG to write.")
@click.option("--at", "at_s", type=float, default=None, help="Seconds into the log (default: its end).")
def picture(file: str, output: str, at_s: float | None) -> None:
    """Draw the top view of what Foxglove's 3D panel shows from a log (its foxglove.* channels)."""
    from shared.viz.picture import draw, scene_at

    scene = scene_at(Path(file), at_s)
    if not scene.entities and scene.base is None:
        raise click.ClickException(f"{file} has no foxglove.* scene channels")
    draw(scene, Path(output), f"{Path(file).name} at {scene.end_s:.1f} s")
    click.echo(f"wrote {output}")


@log.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
def check(file: str) -> None:
    """Would Foxglove show every channel? Schemas against its parser's rules, messages against their schemas."""
    from shared.recording.check import check_log

    checks = check_log(Path(file))
    for c in checks:
        click.echo(f"{'ok ' if c.ok else 'BAD'} {c.topic} ({c.schema}): {c.messages} messages, {c.invalid} invalid")
        for line in c.problems + c.errors:
            click.echo(f"    {line}")
    bad = [c for c in checks if not c.ok]
    click.echo(f"{len(checks) - len(bad)} of {len(checks)} channels accepted")
    raise SystemExit(1 if bad else 0)


@log.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", default=None, help="Output file (default FILE with .recovered.mcap).")
def recover(file: str, output: str | None) -> None:
    """Turn a log cut short (a killed recorder) into a valid, indexed MCAP file."""
    from shared.recording.logfile import recover as run

    src = Path(file)
    dst = Path(output) if output else src.with_suffix(".recovered.mcap")
    counts = run(src, dst)
    click.echo(f"recovered {counts['messages']} messages on {counts['channels']} channels into {dst}")


@click.command()
@zenoh_options(connect=False, listen=True)
@click.option("--secure", "secure_dir", metavar="DIR", default=None, type=click.Path(file_okay=False, path_type=Path),
              help=SECURE_HELP)
@click.option("--insecure", is_flag=True, help="Allow a non-loopback --listen without --secure (with a warning).")
def router(zenoh: ZenohOptions, secure_dir: Path | None, insecure: bool) -> None:
    """Run only the Zenoh router (what the compose file's router container runs); it holds the liveliness token
    of `router`, so `srs status --service router` is its health check."""
    import signal
    import threading

    from shared.keys import alive_key
    from shared.secure.cli import check_exposure
    from shared.secure.profile import use_secure

    use_secure(secure_dir)
    check_exposure(zenoh.listen, insecure)

    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    session = zenoh.open_router()
    token = session.liveliness().declare_token(alive_key("router"))
    click.echo(f"router listening on {zenoh.listen}")
    stop.wait()
    token.undeclare()
    session.close()


@click.command()
@click.option("--registry", default=None, help=REGISTRY_HELP)
@click.option("-o", "--output", default="docker-compose.yml", show_default=True, help="Where to write it ('-' for stdout).")
@click.option("--role", type=click.Choice(ROLES), default="all", show_default=True,
              help="One host's file of a robot + server deployment (the committed ones are deploy/robot.yml, deploy/server.yml).")
@click.option("--replicas", default="", metavar="NAME=N,...", help=REPLICAS_HELP)
@click.option("--secure", "secure_dir", metavar="DIR", default=None,
              help="The secure variant: every container over TLS with its own credentials from DIR "
                   "(made by `srs secure init DIR`; the committed one is docker-compose.secure.yml).")
@click.option("--robots", default="", metavar="NAME,...",
              help="Several robots in one simulated world (the committed file is deploy/fleet.yml): one sim container "
                   "for them all, a coordinator container per robot; no task container.")
def compose(registry: str | None, output: str, role: Role, replicas: str, secure_dir: str | None, robots: str) -> None:
    """Write docker-compose.yml from the registry: the same services and commands as `srs up` (and, beside it, the
    override docker-compose.publish.yml that publishes the router's port)."""
    from shared.launcher.compose import PUBLISH_FILE, compose_document, publish_document, render_yaml
    from shared.launcher.deployment import parse_replicas
    from shared.launcher.registry import load_registry

    specs = load_registry(_registry_path(registry))
    fleet = _check_robots(robots, None, role)
    doc = compose_document(specs, task=TASK_COMMAND if role == "all" and not fleet else None, role=role,
                           replicas=parse_replicas(replicas, specs), secure=secure_dir, robots=fleet)
    text = render_yaml(doc)
    if output == "-":
        click.echo(text, nl=False)
    else:
        Path(output).write_text(text)
        click.echo(f"wrote {output}")
        if role == "all" and not fleet:
            override = Path(output).with_name(PUBLISH_FILE)
            override.write_text(render_yaml(publish_document()))
            click.echo(f"wrote {override}")


@click.command()
@click.option("--registry", default=None, help=REGISTRY_HELP)
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), default=Path("docs/deployments.png"),
              show_default=True, help="PNG to write.")
def diagram(registry: str | None, output: Path) -> None:
    """Draw the deployments (one host, robot + server, fleet) from the registry's hosts and replicable services."""
    from shared.launcher.diagram import draw
    from shared.launcher.registry import load_registry

    draw(load_registry(_registry_path(registry)), output)
    click.echo(f"wrote {output}")


@click.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@zenoh_options()
@click.option("--rate", default=1.0, show_default=True, help="Pace multiplier for re-publishing (0: as fast as possible).")
@click.option("--topic", "topics", multiple=True, help="Only channels matching this glob (repeatable), e.g. 'srs/v1/kb/*'.")
@click.option("--start", "start_s", type=float, default=None, help="Skip what was logged before this many seconds in.")
@click.option("--end", "end_s", type=float, default=None, help="Stop at this many seconds in.")
@click.option("--prefix", default="srs-replay", show_default=True, help="Re-publish on <prefix>/<topic> ('' for the original keys).")
@click.option("--verify", is_flag=True, help="Re-send each recorded request to the live service and diff the replies.")
@click.option("--only", multiple=True, help="With --verify: only these services (repeatable).")
@click.option("--skip", multiple=True, help="With --verify: not these services (repeatable), e.g. a noisy sim.")
@click.option("--serve", "serve_name", default=None, help="Stand in for service NAME, answering from the log until Ctrl-C.")
@click.option("--foxglove", "to_foxglove", is_flag=True, help="Play the log to Foxglove over WebSocket (at --rate) instead.")
@click.option("--port", default=8765, show_default=True, help="With --foxglove: the WebSocket port on 127.0.0.1.")
@click.option("--wait/--no-wait", "wait_for_viewer", default=True, show_default=True,
              help="With --foxglove: start playing once a client subscribes to a channel, or at once.")
def replay(file: str, zenoh: ZenohOptions, rate: float, topics: tuple[str, ...], start_s: float | None, end_s: float | None,
           prefix: str, verify: bool, only: tuple[str, ...], skip: tuple[str, ...], serve_name: str | None, to_foxglove: bool,
           port: int, wait_for_viewer: bool) -> None:
    """Replay a recorded MCAP log: re-publish it, verify live services against it, stand in for a service, or play
    it to Foxglove."""
    if to_foxglove:
        _play_to_foxglove(Path(file), rate, port, wait_for_viewer)
        return
    from shared.replay.commands import run_replay

    raise SystemExit(run_replay(Path(file), zenoh, rate, topics, start_s, end_s, prefix, verify, only, skip, serve_name))


def _play_to_foxglove(path: Path, rate: float, port: int, wait_for_viewer: bool) -> None:
    """Serve the log on ws://127.0.0.1:PORT, play it once (when a viewer subscribes, with wait), then keep serving
    until Ctrl-C."""
    from shared.viz.live import FirstSubscription, play_log

    listener = FirstSubscription()
    server = _foxglove_server(port, f"srs replay {path.name}", listener)
    stop = threading.Event()
    click.echo(f"Foxglove: open a connection to ws://127.0.0.1:{port} (Foxglove WebSocket); Ctrl-C stops")
    if wait_for_viewer:
        click.echo("playing once a client subscribes to a channel (--no-wait: at once)")
    try:
        sent = play_log(path, server, rate, stop, listener.subscribed if wait_for_viewer else None)
        click.echo(f"played {sent} messages; still serving, Ctrl-C stops")
        stop.wait()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()


def _foxglove_server(port: int, name: str, listener: ServerListener | None = None) -> WebSocketServer:
    """A Foxglove WebSocket server on 127.0.0.1:port, or a one-line error if the port is taken."""
    from shared.viz.live import start

    try:
        return start("127.0.0.1", port, name, listener)
    except Exception as exc:  # the SDK raises its own error type for a port in use
        raise click.ClickException(f"cannot serve Foxglove on 127.0.0.1:{port}: {exc}") from None


@click.command()
@zenoh_options()
@click.option("--port", default=8765, show_default=True, help="The WebSocket port on 127.0.0.1.")
def view(zenoh: ZenohOptions, port: int) -> None:
    """Show the running system in Foxglove, live: a Foxglove WebSocket server on 127.0.0.1 streaming every
    publication on srs/v1/** (the scene channels, events, state) until Ctrl-C."""
    import signal

    from shared.viz.live import LiveView

    session = zenoh.open_client()
    server = _foxglove_server(port, "srs view")
    live = LiveView(session, server)
    click.echo(f"Foxglove: open a connection to ws://127.0.0.1:{port} (Foxglove WebSocket); Ctrl-C stops")
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    try:
        done.wait()
    except KeyboardInterrupt:
        pass
    finally:
        live.close()
        server.stop()
        session.close()


commands = [up, serve, status, log, router, compose, diagram, replay, view]


@click.command("rpc")
@click.option("-n", "--calls", default=5000, show_default=True, help="Round trips per side.")
def bench_rpc(calls: int) -> None:
    """Typed RPC round trip p50/p99 and calls/s, against a raw Zenoh get/queryable pair."""
    import tempfile

    from shared.bench import emit
    from shared.bench_backbone import bench_rpc as run

    with tempfile.TemporaryDirectory() as d:
        emit("rpc", run(calls, Path(d)))


@click.command("record")
@click.option("-n", "--records", default=50_000, show_default=True, help="Records in the burst.")
def bench_record(records: int) -> None:
    """Recorder exchanges/s, drops at 1,000/s, and RPC slowdown with recording on versus off."""
    import tempfile

    from shared.bench import emit
    from shared.bench_backbone import bench_record as run

    with tempfile.TemporaryDirectory() as d:
        emit("record", run(records, Path(d)))


benches = [bench_rpc, bench_record]
