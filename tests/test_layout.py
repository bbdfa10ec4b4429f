"""The house rules of the layout: no service imports another service, and shared/ imports no service, so each
service stays its own process with its own folder (what two services share lives in shared/, harnesses that
drive several live in harness/); every command a services/<name>/cli.py or harness/cli.py exports is listed in
`srs`'s command table."""

from __future__ import annotations

import ast
from pathlib import Path

import click

from shared.cli import discover
from shared.command_table import BENCHES, COMMANDS
from shared.command_table_writer import TABLE, render

ROOT = Path(__file__).resolve().parents[1]
SERVICES = sorted(p.name for p in (ROOT / "services").iterdir() if (p / "__init__.py").is_file())


def _imported_services(path: Path) -> set[str]:
    """The service packages a module imports, statically (import and from-import, at any depth)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
            [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else []
        for name in names:
            parts = name.split(".")
            if parts[0] == "services" and len(parts) > 1:
                found.add(parts[1])
    return found


def test_the_services_are_found() -> None:
    assert {"coordinator", "grounding", "kb", "planner", "sim"} <= set(SERVICES)


def test_no_service_imports_another_service() -> None:
    offences = [f"{path.relative_to(ROOT)} imports services.{other}"
                for name in SERVICES for path in sorted((ROOT / "services" / name).rglob("*.py"))
                for other in sorted(_imported_services(path) - {name})]
    assert offences == []


def test_shared_imports_no_service() -> None:
    offences = [f"{path.relative_to(ROOT)} imports services.{other}"
                for path in sorted((ROOT / "shared").rglob("*.py")) for other in sorted(_imported_services(path))]
    assert offences == []


def test_the_check_sees_an_import(tmp_path: Path) -> None:
    module = tmp_path / "m.py"
    module.write_text("import os\nfrom services.kb.service import build\ndef f():\n    import services.sim.world\n")
    assert _imported_services(module) == {"kb", "sim"}


def test_the_command_table_is_what_its_writer_writes_from_discovery() -> None:
    """A command added, renamed or re-worded in a cli.py needs its line in shared/command_table.py, where `srs` finds
    it without importing every module (and `srs --help` lists it): `python -m shared.command_table_writer` writes it."""
    assert TABLE.read_text() == render(), "shared/command_table.py is stale: run python -m shared.command_table_writer"
    for kind, table in (("commands", COMMANDS), ("benches", BENCHES)):
        for name, (_, cmd) in discover(kind).items():
            stand_in = click.Command(name, help=table[name][1])
            assert all(stand_in.get_short_help_str(n) == cmd.get_short_help_str(n) for n in range(10, 200)), (kind, name)
