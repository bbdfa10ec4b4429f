"""The one `srs` command. Backbone commands live here; each service adds its own from
`services/<name>/cli.py`, and the harnesses theirs from `harness/cli.py`; each exports `commands` (top-level)
and `benches` (under `srs bench`).

Service CLI modules import only click at module level so that `srs --help` stays fast.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path
from typing import Any

import click

import services
from shared.errors import DomainError


class SrsGroup(click.Group):
    """The command group that turns a DomainError of any command, or a file it cannot open or write, into a
    one-line message and exit code 1."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except DomainError as exc:
            raise click.ClickException(exc.message) from None
        except (FileNotFoundError, PermissionError, IsADirectoryError, NotADirectoryError) as exc:
            raise click.ClickException(f"{exc.strerror}: {exc.filename}") from None


@click.group(cls=SrsGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--secure", "secure_dir", metavar="DIR", default=None, type=click.Path(file_okay=False, path_type=Path),
              help="Credentials directory: talk to a secure `srs up` over TLS (also env SRS_SECURE).")
@click.option("--identity", default=None, help="Whose certificate to use with --secure (default: operator).")
def main(secure_dir: Path | None, identity: str | None) -> None:
    """SRS fetch-and-carry over Zenoh: plan, ground, coordinate, simulate, record, replay."""
    from shared.secure.cli import use_secure

    use_secure(secure_dir, identity)


@main.group()
def bench() -> None:
    """Benchmarks. Each prints its figures, then one JSON object on its last line."""


def _discover() -> None:
    """Mount the commands the backbone, every service package and the harnesses contribute."""
    for mod in ("shared.backbone_cli", "shared.secure.cli", "harness.cli") + tuple(
        f"services.{m.name}.cli" for m in pkgutil.iter_modules(services.__path__) if m.ispkg
    ):
        try:
            module = importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name == mod:
                continue
            raise
        for cmd in getattr(module, "commands", []):
            main.add_command(cmd)
        for cmd in getattr(module, "benches", []):
            bench.add_command(cmd)


_discover()

if __name__ == "__main__":
    main()
