"""Read PDDL text into nested lists of line-tagged symbols, so later errors can name the line."""

from __future__ import annotations

import re
from dataclasses import dataclass

_TOKEN = re.compile(r"\n|;[^\n]*|\(|\)|[^\s();]+")


class PddlError(Exception):
    """A PDDL input the planner rejects, with the line it comes from (1-based; 0 when unknown)."""

    def __init__(self, message: str, line: int = 0) -> None:
        super().__init__(f"line {line}: {message}" if line else message)
        self.line = line


@dataclass(slots=True)
class Sym:
    """A lower-cased PDDL symbol and the line it appears on (PDDL is case-insensitive)."""

    text: str
    line: int


@dataclass(slots=True)
class SList:
    """A parenthesised list and the line of its opening parenthesis."""

    items: list[SList | Sym]
    line: int

    def head(self) -> str:
        """The first symbol of the list, or '' when it is empty or starts with a list."""
        return self.items[0].text if self.items and isinstance(self.items[0], Sym) else ""


def read(text: str) -> SList:
    """Parse one top-level parenthesised expression; comments (';' to end of line) are ignored."""
    stack: list[SList] = []
    items: list[SList | Sym] | None = None
    top: SList | None = None
    line = 1
    for tok in _TOKEN.findall(text.lower()):
        if tok == "(":
            lst = SList([], line)
            if items is not None:
                items.append(lst)
            stack.append(lst)
            items = lst.items
        elif tok == ")":
            if not stack:
                raise PddlError("unbalanced ')'", line)
            done = stack.pop()
            if stack:
                items = stack[-1].items
            elif top is None:
                top = done
                items = None
            else:
                raise PddlError("text after the end of the definition", line)
        elif tok == "\n":
            line += 1
        elif tok[0] == ";":
            continue
        elif items is None:
            raise PddlError(f"symbol {tok!r} outside any parenthesis", line)
        else:
            items.append(Sym(tok, line))
    if stack:
        raise PddlError("unbalanced '(': missing ')'", stack[-1].line)
    if top is None:
        raise PddlError("empty input: no PDDL definition")
    return top
