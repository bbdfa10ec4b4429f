"""JSON Schemas from msgspec types, post-processed into the form Foxglove's parser accepts:
top-level `type: object` and every `$ref` inlined (no `$defs`)."""

from __future__ import annotations

import copy
from typing import Any

import msgspec

from shared.messages.record import Exchange


def _inline(node: Any, defs: dict[str, Any], seen: tuple[str, ...] = ()) -> Any:
    if isinstance(node, dict):
        ref = node.get("$ref")
        if isinstance(ref, str) and ref.startswith("#/$defs/"):
            name = ref.removeprefix("#/$defs/")
            if name in seen:  # a recursive type: leave it open rather than loop
                return {"type": "object"}
            return _inline(copy.deepcopy(defs[name]), defs, seen + (name,))
        return {k: _inline(v, defs, seen) for k, v in node.items() if k != "$defs"}
    if isinstance(node, list):
        return [_inline(v, defs, seen) for v in node]
    return node


def foxglove_schema(tp: Any) -> dict[str, Any]:
    """The JSON Schema of a msgspec type, inlined, with a top-level object."""
    raw = msgspec.json.schema(tp)
    out = _inline(raw, raw.get("$defs", {}))
    if out.get("type") != "object":
        out = {"type": "object", "properties": {"value": out}, "required": ["value"]}
    return out


def exchange_schema(request: dict[str, Any] | None, reply: dict[str, Any] | None) -> dict[str, Any]:
    """Schema of an Exchange on one method's channel, its payloads typed by the method's own schemas."""
    out = foxglove_schema(Exchange)
    props = out["properties"]
    if request is not None:
        props["request"] = request
    if reply is not None:
        props["reply"] = {"anyOf": [reply, {"type": "null"}]}
    return out
