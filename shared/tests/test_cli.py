"""The `srs` command: every service's commands mounted from the command table, help that loads nothing heavy,
and a command that imports only its own module."""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import subprocess
import sys

import click

import services
from shared.cli import bench, main
from shared.command_table import BENCHES, COMMANDS

HEAVY = ["numpy", "zenoh", "pybullet", "pyoxigraph", "shapely", "matplotlib", "mcap", "msgspec", "rich"]
COMMAND_MODULES = sorted({module for module, _ in (*COMMANDS.values(), *BENCHES.values())})


def discover() -> dict[str, dict[str, tuple[str, click.Command]]]:
    """What every module that may export commands exports (the backbone's, harness/cli.py, each
    services/<name>/cli.py), by list ("commands", "benches") and name, with the exporting module."""
    found: dict[str, dict[str, tuple[str, click.Command]]] = {"commands": {}, "benches": {}}
    for mod in ("shared.backbone_cli", "shared.secure.cli", "harness.cli") + tuple(
        f"services.{m.name}.cli" for m in pkgutil.iter_modules(services.__path__) if m.ispkg
    ):
        try:
            module = importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name == mod:
                continue
            raise
        for kind, named in found.items():
            for cmd in getattr(module, kind, []):
                assert cmd.name not in named, f"{kind} {cmd.name!r} exported by {named[cmd.name][0]} and {mod}"
                named[cmd.name] = (mod, cmd)
    return found


def _srs(code: str, *args: str) -> subprocess.CompletedProcess[str]:
    """Run `srs ARGS` in a fresh process (80 columns), then `code`, even when srs exits."""
    script = f"import sys\nfrom shared.cli import main\ntry:\n    main({list(args)!r}, prog_name='srs')\nfinally:\n    {code}"
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60,
                          env=os.environ | {"COLUMNS": "80"})


def _loaded(out: subprocess.CompletedProcess[str]) -> list[str]:
    """The modules the run reported as loaded (its last line)."""
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.splitlines()[-1])


def test_help_imports_nothing_heavy():
    out = _srs(f"print(__import__('json').dumps([m for m in {HEAVY!r} if m in sys.modules]))", "--help")
    assert _loaded(out) == []


def test_the_command_table_lists_exactly_what_discovery_finds_with_its_one_line_help():
    found = discover()
    for kind, table in (("commands", COMMANDS), ("benches", BENCHES)):
        assert {name: module for name, (module, _) in found[kind].items()} == {n: m for n, (m, _) in table.items()}, kind
        for name, (_, cmd) in found[kind].items():
            assert table[name][1] == cmd.get_short_help_str(limit=10**6), (kind, name)
            stand_in = click.Command(name, help=table[name][1])
            assert all(stand_in.get_short_help_str(n) == cmd.get_short_help_str(n) for n in range(10, 200)), (kind, name)


def test_help_lists_every_command_as_click_would_without_importing_any():
    found = discover()
    for path, eager in (((), click.Group(commands={n: c for n, (_, c) in found["commands"].items()} | {"bench": bench})),
                        (("bench",), click.Group(commands={n: c for n, (_, c) in found["benches"].items()}))):
        ctx = click.Context(eager, terminal_width=78)  # what click makes of 80 columns
        formatter = ctx.make_formatter()
        eager.format_commands(ctx, formatter)
        assert "plan" in formatter.getvalue() or "planner" in formatter.getvalue()
        out = _srs(f"print(__import__('json').dumps([m for m in {COMMAND_MODULES!r} if m in sys.modules]))", *path, "--help")
        assert formatter.getvalue() in out.stdout, (path, out.stdout)
        assert _loaded(out) == [], path


def test_a_command_imports_only_its_own_module():
    loaded = f"print(__import__('json').dumps([m for m in {COMMAND_MODULES!r} if m in sys.modules]))"
    assert _loaded(_srs(loaded, "plan", "--help")) == ["services.planner.cli"]
    assert _loaded(_srs(loaded, "bench", "planner", "--help")) == ["services.planner.cli"]
    assert _loaded(_srs(loaded, "fetch", "--help")) == ["services.coordinator.cli"]


def test_an_unknown_command_is_refused_in_one_line():
    out = subprocess.run([sys.executable, "-m", "shared.cli", "nosuch"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "No such command 'nosuch'" in out.stderr and "Traceback" not in out.stderr


def test_every_listed_command_is_mounted():
    ctx = click.Context(main)
    assert main.list_commands(ctx) == sorted({*COMMANDS, "bench"})
    assert all(main.get_command(ctx, name) is not None for name in COMMANDS)
    assert all(bench.get_command(ctx, name) is not None for name in BENCHES)


def test_status_without_a_router_says_nothing_is_alive():
    out = subprocess.run([sys.executable, "-m", "shared.cli", "status", "--connect", "tcp/127.0.0.1:1", "--json"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "no Zenoh router at tcp/127.0.0.1:1" in out.stderr
