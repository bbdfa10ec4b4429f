"""JSON Schemas from msgspec types, post-processed into the form Foxglove's parser accepts (the rules are in
shared/recording/schema_rules.py): a top-level object, every `$ref` inlined, `$schema` 2020-12, optional
fields as their own type (messages omit them when absent: every message Struct has omit_defaults), `Literal`s
as typed enums, homogeneous tuples as arrays of one type, tagged unions as one object holding every variant's
fields, and no keyword left pointing at inlined `$defs`."""

from __future__ import annotations

import copy
from typing import Any

import msgspec

from shared.messages.record import Exchange
from shared.recording.schema_rules import DRAFT_2020_12

ANY_OBJECT: dict[str, Any] = {"type": "object", "properties": {}, "additionalProperties": True}
ENUM_TYPES = ((bool, "boolean"), (str, "string"), (int, "integer"), (float, "number"))


def _inline(node: Any, defs: dict[str, Any], seen: tuple[str, ...] = ()) -> Any:
    if isinstance(node, dict):
        ref = node.get("$ref")
        if isinstance(ref, str) and ref.startswith("#/$defs/"):
            name = ref.removeprefix("#/$defs/")
            if name in seen:  # a recursive type: leave it open rather than loop
                return dict(ANY_OBJECT)
            return _inline(copy.deepcopy(defs[name]), defs, seen + (name,))
        return {k: _inline(v, defs, seen) for k, v in node.items() if k not in ("$defs", "discriminator")}
    if isinstance(node, list):
        return [_inline(v, defs, seen) for v in node]
    return node


def _enum_type(values: list[Any]) -> str | None:
    for tp, name in ENUM_TYPES:
        if all(isinstance(v, tp) and (tp is bool or not isinstance(v, bool)) for v in values):
            return name
    return None


def _merge_objects(alternatives: list[dict[str, Any]]) -> dict[str, Any]:
    """One object for a union of objects (a tagged union): every variant's fields, required only if in all."""
    props: dict[str, Any] = {}
    for alt in alternatives:
        for name, field in alt.get("properties", {}).items():
            old = props.get(name)
            if old is not None and "enum" in old and "enum" in field:
                field = {**old, "enum": old["enum"] + [v for v in field["enum"] if v not in old["enum"]]}
            props[name] = field if old is None or "enum" in field else old
    required = set.intersection(*(set(a.get("required", [])) for a in alternatives))
    out: dict[str, Any] = {"type": "object", "properties": props}
    if required:
        out["required"] = [name for name in props if name in required]
    return out


def _normalise(node: dict[str, Any]) -> dict[str, Any]:
    """One schema node in Foxglove's form, its children first."""
    node = {k: _children(k, v) for k, v in node.items()}
    if "anyOf" in node:
        alts = [a for a in node.pop("anyOf") if a.get("type") != "null"]
        if node.get("default", 0) is None:
            del node["default"]
        merged = alts[0] if len(alts) == 1 else _merge_objects(alts) if all(a.get("type") == "object" for a in alts) else None
        if merged is None:
            raise ValueError(f"a union Foxglove cannot show: {alts}")
        node = {**merged, **{k: v for k, v in node.items() if k not in merged}}
    if "enum" in node and "type" not in node:
        kind = _enum_type(node["enum"])
        if kind in ("integer", "number"):
            node = {k: v for k, v in node.items() if k != "enum"} | {"oneOf": [{"title": str(v), "const": v} for v in node["enum"]]}
        elif kind is not None:
            node["type"] = kind
    if "prefixItems" in node:
        first, *rest = node.pop("prefixItems")
        if any(r != first for r in rest):
            raise ValueError(f"a tuple of mixed types Foxglove cannot show: {[first, *rest]}")
        node["items"] = first
    if node.get("type") == "object":
        node.setdefault("properties", {})
    elif node == {}:  # any JSON value (msgspec.Raw, Any): Foxglove needs a type; every such payload here is an object
        node = dict(ANY_OBJECT)
    return node


def _children(key: str, value: Any) -> Any:
    """The value of keyword `key`, normalised where it holds schemas."""
    if key == "properties":
        return {k: _normalise(v) for k, v in value.items()}
    if key in ("anyOf", "prefixItems"):
        return [_normalise(v) for v in value]
    if key in ("items", "additionalProperties") and isinstance(value, dict):
        return _normalise(value)
    return value


def foxglove_schema(tp: Any) -> dict[str, Any]:
    """The JSON Schema of a msgspec type in Foxglove's form (see the module docstring)."""
    raw = msgspec.json.schema(tp)
    out = _normalise(_inline(raw, raw.get("$defs", {})))
    if out.get("type") != "object":
        out = {"type": "object", "properties": {"value": out}, "required": ["value"]}
    return {"$schema": DRAFT_2020_12, **out}


def exchange_schema(request: dict[str, Any] | None, reply: dict[str, Any] | None) -> dict[str, Any]:
    """Schema of an Exchange on one method's channel, its payloads typed by the method's own schemas (the reply is
    left out of an exchange that has none)."""
    out = foxglove_schema(Exchange)
    props = out["properties"]
    for name, schema in (("request", request), ("reply", reply)):
        if schema is not None:
            props[name] = {k: v for k, v in schema.items() if k != "$schema"}
    return out


def log_time_attachment(log_ns: int) -> bytes:
    """The attachment of a publication that says when to log it: its log time in ns, 8 bytes little-endian."""
    return log_ns.to_bytes(8, "little")


def attached_log_time(attachment: bytes | None) -> int | None:
    """The log time a publication's attachment gives, if it gives one."""
    return int.from_bytes(attachment, "little") if attachment is not None and len(attachment) == 8 else None
