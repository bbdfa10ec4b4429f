"""The `srs` command: every service's commands mounted from the command table, help that loads nothing heavy,
and a command that imports only its own module."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import click

from shared.cli import LazyGroup, bench, discover, main
from shared.command_table import BENCHES, COMMANDS

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ["numpy", "zenoh", "pybullet", "pyoxigraph", "shapely", "matplotlib", "mcap", "msgspec", "rich"]
COMMAND_MODULES = sorted({module for module, _ in (*COMMANDS.values(), *BENCHES.values())})


def _srs(watched: list[str], *args: str, env: dict[str, str] | None = None) -> tuple[str, list[str]]:
    """Run `srs ARGS` in a fresh process (80 columns, `env` added): what it printed, and which of `watched` it had
    imported."""
    script = (f"import json, sys\nfrom shared.cli import main\ntry:\n    main({list(args)!r}, prog_name='srs')\n"
              f"finally:\n    print(json.dumps([m for m in {watched!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60,
                         env=os.environ | {"COLUMNS": "80"} | (env or {}))
    assert out.returncode == 0, out.stderr
    *printed, loaded = out.stdout.splitlines()
    return "\n".join(printed), json.loads(loaded)


def test_help_and_a_small_plan_import_nothing_heavy():
    assert _srs(HEAVY, "--help")[1] == []
    gripper = ROOT / "services/planner/benchmarks/ipc/gripper"
    printed, loaded = _srs(HEAVY, "plan", "--domain", str(gripper / "domain.pddl"), "--problem", str(gripper / "task01.pddl"))
    assert "; 11 steps" in printed and loaded == []


def test_help_lists_every_command_as_click_would_without_importing_any():
    commands, benches = ({n: c for n, (_, c) in discover(kind).items()} for kind in ("commands", "benches"))
    for path, eager in (((), click.Group(commands=commands | {"bench": bench})), (("bench",), click.Group(commands=benches))):
        ctx = click.Context(eager, terminal_width=78)  # what click makes of 80 columns
        formatter = ctx.make_formatter()
        eager.format_commands(ctx, formatter)
        assert "plan" in formatter.getvalue() or "planner" in formatter.getvalue()
        printed, loaded = _srs(COMMAND_MODULES, *path, "--help")
        assert formatter.getvalue().rstrip("\n") in printed, (path, printed)
        assert loaded == [], path


def test_a_command_imports_only_its_own_module():
    assert _srs(COMMAND_MODULES, "plan", "--help")[1] == ["services.planner.cli"]
    assert _srs(COMMAND_MODULES, "bench", "planner", "--help")[1] == ["services.planner.cli"]
    assert _srs(COMMAND_MODULES, "fetch", "--help")[1] == ["services.coordinator.cli"]


def test_completing_a_command_name_imports_no_command_and_offers_its_own_help():
    """Shell completion (what `eval "$(_SRS_COMPLETE=zsh_source srs)"` sets up) runs at every Tab: it must be as
    quick as `srs --help`, and offer the names and one-line help click would."""
    for words, offered in (("srs pl", {"plan", "plot"}), ("srs bench pl", {"planner"}), ("srs st", {"status"})):
        printed, loaded = _srs(COMMAND_MODULES, env={"_SRS_COMPLETE": "zsh_complete", "COMP_WORDS": words,
                                                     "COMP_CWORD": str(len(words.split()) - 1)})
        assert loaded == [], words
        lines = printed.splitlines()  # zsh: type, value, help; three lines per offer
        table = BENCHES if words.startswith("srs bench") else COMMANDS
        helps = {lines[i + 1]: lines[i + 2] for i in range(0, len(lines), 3)}
        assert set(helps) == offered, words
        real = {name: cmd for name, (_, cmd) in discover("benches" if table is BENCHES else "commands").items()}
        assert all(helps[name] == real[name].get_short_help_str() for name in offered), helps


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


def test_a_command_missing_from_the_table_is_still_found():
    group = LazyGroup(table={n: e for n, e in COMMANDS.items() if n != "plan"}, exports="commands")
    ctx = click.Context(group)
    assert "plan" not in group.list_commands(ctx)
    assert group.get_command(ctx, "plan").name == "plan" and group.get_command(ctx, "nosuch") is None
