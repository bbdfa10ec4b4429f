"""Write shared/command_table.py from what the command modules really export (`python -m shared.command_table_writer`),
so a command added, renamed or re-worded needs no hand edit of the table; tests/test_layout.py checks it is current."""

from __future__ import annotations

import textwrap
from pathlib import Path

TABLE = Path(__file__).with_name("command_table.py")
WIDTH = 120
TABLES = (("COMMANDS", "commands", "# name -> (module exporting it in `commands`, one-line help)"),
          ("BENCHES", "benches", "# name -> (module exporting it in `benches`, one-line help), mounted under `srs bench`"))


def _entry(name: str, module: str, help_line: str) -> list[str]:
    """One table entry `"name": ("module", "help …"),`, the help split at spaces into string literals that fit."""
    wrapper = textwrap.TextWrapper(WIDTH - 3, initial_indent=f'    "{name}": ("{module}", "',
                                   subsequent_indent=" " * (len(name) + 9) + '"', break_long_words=False,
                                   break_on_hyphens=False)
    *lines, last = wrapper.wrap(help_line)
    return [line + ' "' for line in lines] + [last + '"),']


def render() -> str:
    """The whole text of shared/command_table.py: its head as it stands, then both tables from discovery."""
    from shared.cli import discover

    head = TABLE.read_text().split(TABLES[0][2])[0]
    body: list[str] = []
    for variable, exports, comment in TABLES:
        found = discover(exports)
        body += [comment, f"{variable}: dict[str, tuple[str, str]] = {{"]
        for name in sorted(found):
            module, cmd = found[name]
            body += _entry(name, module, cmd.get_short_help_str(limit=10**6))
        body += ["}", ""]
    return head + "\n".join(body)


if __name__ == "__main__":
    TABLE.write_text(render())
