"""Read PDDL text into nested lists of lower-cased symbols; the line of a list or symbol is found
from the text only when an error names it."""

from __future__ import annotations

import re
from pathlib import Path
from typing import TypeAlias

from shared.errors import DomainError

_TOKEN = re.compile(r"\n|;[^\n]*|\(|\)|[^\s();]+")
_FAST_TOKEN = re.compile(r";[^\n]*|\(|\)|[^\s();]+")
_COMMENT = re.compile(r";[^\n]*")
_PARENS = re.compile(r"([()])")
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


Node: TypeAlias = str | list["Node"]
"""A lower-cased symbol (PDDL is case-insensitive) or a parenthesised list of nodes."""
Where: TypeAlias = list[Node] | tuple[list[Node], int]
"""Where an error lies: a list, or a list and the index of a symbol in it."""


class Located(PddlError):
    """An error found in a read tree: the reader's `Source` turns `where` into its line."""

    def __init__(self, message: str, where: Where) -> None:
        super().__init__(message)
        self.text, self.where = message, where


class _SList:
    """A list and the line of its opening parenthesis, built only to diagnose malformed text."""

    __slots__ = ("items", "line")

    def __init__(self, items: list[_SList | str], line: int) -> None:
        self.items, self.line = items, line

    def head(self) -> str:
        """The first symbol of the list, or '' when it is empty or starts with a list."""
        return self.items[0] if self.items and isinstance(self.items[0], str) else ""


def read_file(path: Path | str) -> str:
    """A PDDL file's text; a file that is not UTF-8 text (binary, Latin-1 ...) fails with the byte
    offset and line of the first bad byte, and a leading byte-order mark is dropped."""
    data = Path(path).read_bytes()
    nul = data.find(b"\0")
    if nul >= 0:
        raise PddlError(f"binary data, not PDDL text: NUL byte at byte offset {nul}", data.count(b"\n", 0, nul) + 1)
    try:
        # Plain UTF-8 and the mark stripped here: the 'utf-8-sig' codec would be imported on the
        # first call of every fresh process (about a millisecond).
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise PddlError(f"not UTF-8 text: byte 0x{data[exc.start]:02x} at byte offset {exc.start}", line) from None


def read(text: str) -> list[Node]:
    """Parse one top-level parenthesised expression into nested lists of symbols; comments (';' to
    end of line) are ignored.  The text is split at parentheses, so Python steps once per list and
    the symbols between are split off in C (parsing is most of a small task's time); malformed text
    is read again by `_diagnose` for a line-numbered error."""
    parts = _PARENS.split(_COMMENT.sub("", text.lower().removeprefix("\ufeff")))
    root: list[Node] = parts[0].split()  # type: ignore[assignment]
    cur = root
    stack: list[list[Node]] = []
    it = iter(parts)
    next(it)
    try:
        for paren, chunk in zip(it, it, strict=True):
            if paren == "(":
                new: list[Node] = []
                cur.append(new)
                stack.append(cur)
                cur = new
                if len(stack) > MAX_DEPTH:
                    break
            else:
                cur = stack.pop()
            if chunk and not chunk.isspace():
                cur.extend(chunk.split())
    except IndexError:
        pass
    else:
        if not stack and len(root) == 1 and isinstance(root[0], list):
            return root[0]
    _diagnose(text)
    raise PddlError("malformed PDDL text")  # _diagnose always raises first; kept for the type checker


class Source:
    """The text a tree was read from: finds the line of a list or symbol, only when an error needs it
    (the k-th list or symbol met in document order is the k-th '(' or symbol token of the text)."""

    def __init__(self, text: str, tree: list[Node]) -> None:
        self.text, self.tree = text.removeprefix("\ufeff"), tree

    def line(self, where: Where) -> int:
        """The 1-based line of a list, or of the symbol at (list, index); 0 if it is not in the tree."""
        target, index = (where, -1) if isinstance(where, list) else where
        count = _position(self.tree, target, index)
        if count is None:
            return 0
        offsets = (m.start() for m in _FAST_TOKEN.finditer(self.text) if m.group() != ")" and m.group()[0] != ";")
        for k, offset in enumerate(offsets):
            if k == count:
                return self.text.count("\n", 0, offset) + 1
        return 0

    def locate(self, exc: Located) -> PddlError:
        """The error with its line."""
        return PddlError(exc.text, self.line(exc.where))


def _position(tree: list[Node], target: list[Node], index: int) -> int | None:
    """The count of '(' and symbol tokens before `target` (or before its symbol at `index`) in
    document order; None when `target` is not in the tree.  Iterative, as the tree may be deep."""
    count = 0
    stack: list[tuple[list[Node], int]] = [(tree, 0)]
    while stack:
        lst, i = stack.pop()
        if i == 0:
            if lst is target and index < 0:
                return count
            count += 1
        if lst is target and i == index:
            return count
        if i < len(lst):
            stack.append((lst, i + 1))
            item = lst[i]
            if isinstance(item, list):
                stack.append((item, 0))
            else:
                count += 1
    return None


def _diagnose(text: str) -> None:
    """Read malformed text again, tracking lines, and raise the error that says where it breaks."""
    stack: list[_SList] = []
    items: list[_SList | str] | None = None
    top: _SList | None = None
    unclosed: _SList | None = None
    line = 1
    for tok in _TOKEN.findall(text.lower().removeprefix("\ufeff")):
        if tok == "(":
            if len(stack) >= MAX_DEPTH:
                raise PddlError(f"parentheses nested deeper than {MAX_DEPTH} levels", line)
            lst = _SList([], line)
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
            items.append(tok)
    if stack:
        opened = unclosed or _last_open(stack)
        raise PddlError(f"unbalanced '(': a ')' is missing in the list opened here{_named(opened)}", opened.line)
    raise PddlError("empty input: no PDDL definition")


def _last_open(stack: list[_SList]) -> _SList:
    """The list to blame for a missing ')' at the end of the text: the innermost open one, except
    that a still-open `define` points to its last section, which took define's ')' as its own."""
    if len(stack) == 1:
        sections = [i for i in stack[0].items[2:] if isinstance(i, _SList)]
        if sections:
            return sections[-1]
    return stack[-1]


def _named(lst: _SList) -> str:
    """' (:action NAME ...)' or ' (HEAD ...)' to name an unclosed list in an error, '' if it has no head."""
    head = lst.head()
    if not head:
        return ""
    name = lst.items[1] if head in (":action", ":derived", ":durative-action") and len(lst.items) > 1 else None
    return f" ({head} {name} ...)" if isinstance(name, str) else f" ({head} ...)"
