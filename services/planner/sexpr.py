"""Read PDDL text into nested lists of line-tagged symbols, so later errors can name the line."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from shared.errors import DomainError

_TOKEN = re.compile(r"\n|;[^\n]*|\(|\)|[^\s();]+")
MAX_DEPTH = 100
"""Deepest nesting of parentheses accepted: real PDDL stays far below it, and it bounds the
recursion of the later passes (formula normalisation) well inside Python's stack."""
SECTIONS = frozenset(
    {":requirements", ":types", ":constants", ":predicates", ":functions", ":action", ":durative-action", ":derived", ":domain", ":objects", ":init", ":goal", ":metric"}
)
"""Section keywords: they open lists directly under `define`, so one found deeper shows which
earlier list lacks its `)`."""


class PddlError(DomainError):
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


def read_file(path: Path | str) -> str:
    """A PDDL file's text; a file that is not UTF-8 text (binary, Latin-1 ...) fails with the byte
    offset and line of the first bad byte, and a leading byte-order mark is dropped."""
    data = Path(path).read_bytes()
    nul = data.find(b"\0")
    if nul >= 0:
        raise PddlError(f"binary data, not PDDL text: NUL byte at byte offset {nul}", data.count(b"\n", 0, nul) + 1)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise PddlError(f"not UTF-8 text: byte 0x{data[exc.start]:02x} at byte offset {exc.start}", line) from None


def read(text: str) -> SList:
    """Parse one top-level parenthesised expression; comments (';' to end of line) are ignored."""
    stack: list[SList] = []
    items: list[SList | Sym] | None = None
    top: SList | None = None
    unclosed: SList | None = None
    line = 1
    for tok in _TOKEN.findall(text.lower().removeprefix("\ufeff")):
        if tok == "(":
            if len(stack) >= MAX_DEPTH:
                raise PddlError(f"parentheses nested deeper than {MAX_DEPTH} levels", line)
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
            if not items and tok in SECTIONS and len(stack) > 2 and unclosed is None:
                unclosed = stack[-2]
            items.append(Sym(tok, line))
    if stack:
        opened = unclosed or _last_open(stack)
        raise PddlError(f"unbalanced '(': a ')' is missing in the list opened here{_named(opened)}", opened.line)
    if top is None:
        raise PddlError("empty input: no PDDL definition")
    return top


def _last_open(stack: list[SList]) -> SList:
    """The list to blame for a missing ')' at the end of the text: the innermost open one, except
    that a still-open `define` points to its last section, which took define's ')' as its own."""
    if len(stack) == 1:
        sections = [i for i in stack[0].items[2:] if isinstance(i, SList)]
        if sections:
            return sections[-1]
    return stack[-1]


def _named(lst: SList) -> str:
    """' (:action NAME ...)' or ' (HEAD ...)' to name an unclosed list in an error, '' if it has no head."""
    head = lst.head()
    if not head:
        return ""
    name = lst.items[1] if head in (":action", ":derived", ":durative-action") and len(lst.items) > 1 else None
    return f" ({head} {name.text} ...)" if isinstance(name, Sym) else f" ({head} ...)"
