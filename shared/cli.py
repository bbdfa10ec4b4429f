"""The one `srs` command. Backbone commands live here; each service adds its own from
`services/<name>/cli.py`, and the harnesses theirs from `harness/cli.py`; each exports `commands` (top-level)
and `benches` (under `srs bench`).

Commands load lazily from the table in shared/command_table.py: `srs NAME` imports only the module that exports
NAME, and `srs --help` none of them, so that a command starts in little more than the interpreter and click (the
"startup" figures of `srs bench planner`). Command modules import only click at module level.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from gettext import gettext
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from shared.command_table import BENCHES, COMMANDS
from shared.errors import DomainError

if TYPE_CHECKING:
    from click.shell_completion import CompletionItem


def discover(exports: str) -> dict[str, tuple[str, click.Command]]:
    """What the modules that may export commands (the backbone's, harness/cli.py, each services/<name>/cli.py)
    export in their list `exports` ("commands" or "benches"), by name, with the exporting module: what the
    command table must list."""
    import pkgutil

    import services

    found: dict[str, tuple[str, click.Command]] = {}
    for mod in ("shared.backbone_cli", "shared.secure.cli", "harness.cli") + tuple(
        f"services.{m.name}.cli" for m in pkgutil.iter_modules(services.__path__) if m.ispkg
    ):
        try:
            module = importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name == mod:
                continue
            raise
        for cmd in getattr(module, exports, []):
            if cmd.name in found:
                raise click.ClickException(f"{exports} {cmd.name!r} exported by both {found[cmd.name][0]} and {mod}")
            found[str(cmd.name)] = (mod, cmd)
    return found


class LazyGroup(click.Group):
    """A group whose commands are imported on first use from the module `table` names for them (exported in the
    module's list called `exports`); its help lists them with the table's one-line help, importing none."""

    def __init__(self, *args: Any, table: Mapping[str, tuple[str, str]], exports: str, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.table = table
        self.exports = exports

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*self.commands, *self.table})

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands:
            if cmd_name in self.table:
                found = {cmd.name: cmd for cmd in getattr(importlib.import_module(self.table[cmd_name][0]), self.exports)}
            else:  # missing from the table (tests/test_layout.py says so): still found, by importing every module
                found = {name: cmd for name, (_, cmd) in discover(self.exports).items()}
            if cmd_name in found:
                self.add_command(found[cmd_name], cmd_name)
        return self.commands.get(cmd_name)

    def _shown(self, ctx: click.Context) -> list[tuple[str, click.Command]]:
        """The commands to list, by name: each imported one, or else a stand-in carrying the table's one-line help."""
        listed = [(name, self.commands.get(name) or click.Command(name, help=self.table[name][1]))
                  for name in self.list_commands(ctx)]
        return [(name, cmd) for name, cmd in listed if not cmd.hidden]

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """Click's command list, with the one-line help of a command not imported yet taken from the table."""
        shown = self._shown(ctx)
        if shown:
            limit = formatter.width - 6 - max(len(name) for name, _ in shown)
            with formatter.section(gettext("Commands")):
                formatter.write_dl([(name, cmd.get_short_help_str(limit)) for name, cmd in shown])

    def shell_complete(self, ctx: click.Context, incomplete: str) -> list[CompletionItem]:
        """Shell completion of command names from the table (click's own imports every command to read its help)."""
        from click.shell_completion import CompletionItem

        return [CompletionItem(name, help=cmd.get_short_help_str()) for name, cmd in self._shown(ctx)
                if name.startswith(incomplete)] + click.Command.shell_complete(self, ctx, incomplete)


class SrsGroup(LazyGroup):
    """The command group that turns a DomainError of any command, or a file it cannot open or write, into a
    one-line message and exit code 1."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except DomainError as exc:
            raise click.ClickException(exc.message) from None
        except (FileNotFoundError, PermissionError, IsADirectoryError, NotADirectoryError) as exc:
            raise click.ClickException(f"{exc.strerror}: {exc.filename}") from None


@click.group(cls=SrsGroup, table=COMMANDS, exports="commands", context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--secure", "secure_dir", metavar="DIR", default=None, type=click.Path(file_okay=False, path_type=Path),
              help="Credentials directory: talk to a secure `srs up` over TLS (also env SRS_SECURE).")
@click.option("--identity", default=None, help="Whose certificate to use with --secure (default: operator).")
def main(secure_dir: Path | None, identity: str | None) -> None:
    """SRS fetch-and-carry over Zenoh: plan, ground, coordinate, simulate, record, replay."""
    from shared.secure.profile import use_secure

    use_secure(secure_dir, identity)


@main.group(cls=LazyGroup, table=BENCHES, exports="benches")
def bench() -> None:
    """Benchmarks. Each prints its figures, then one JSON object on its last line."""


if __name__ == "__main__":
    main()
