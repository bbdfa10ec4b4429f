"""Names that pick a shipped file (map, scenario, env, robot profile) are names, never paths.

A name is looked up in the list of shipped names; it is never joined to a folder before that, so
`../x`, absolute paths, 1 MB strings or NUL bytes cannot reach the file system. Messages quote the
input only up to a bound (shared.text.quote).
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from shared.errors import DomainError
from shared.messages.errors import ErrorCode
from shared.text import quote

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


class UnknownName(DomainError):
    """A name that is not in the catalogue: bad_request if it cannot be a name, not_found if it is not shipped."""

    def __init__(self, code: ErrorCode, message: str) -> None:
        super().__init__(message)
        self.code = code


def checked_name(kind: str, name: str, known: Iterable[str]) -> str:
    """`name` if it is one of `known`; UnknownName bad_request if it cannot be a name, not_found if it is not shipped."""
    names = sorted(known)
    if not isinstance(name, str) or not _NAME.fullmatch(name) or ".." in name:
        raise UnknownName("bad_request", f"{kind} must be a name (letters, digits, '.', '_', '-'; up to 64), "
                                         f"not {quote(str(name))}; known: {', '.join(names)}")
    if name not in names:
        raise UnknownName("not_found", f"unknown {kind} {quote(name)}; known: {', '.join(names)}")
    return name
