"""Quoting untrusted input in messages and logs, bounded, so a huge or odd name cannot flood either."""

from __future__ import annotations

QUOTE_LIMIT = 200


def quote(text: str, limit: int = QUOTE_LIMIT) -> str:
    """`text` as a Python repr, cut to `limit` characters (the total length is said when cut)."""
    if len(text) <= limit:
        return repr(text)
    return f"{text[:limit]!r}... ({len(text)} characters)"
