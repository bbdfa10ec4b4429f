"""What Foxglove accepts as a channel's JSON Schema, as a checker: the walk of `parseJsonSchema` in Foxglove's
`mcap-support` package (every object has `properties`, every property one `type` of object, array, string,
number, integer, boolean or a `oneOf` of numeric `const`s, every array `items` with such a type), plus the
repository's own rules (docs: issue 12): `$schema` 2020-12 at the top, string enums typed, no keyword that
points at nothing. `problems(schema)` is empty when the schema passes; tests use it as their oracle."""

from __future__ import annotations

from typing import Any

DRAFT_2020_12 = "https://json-schema.org/draft/2020-12/schema"
SCALARS = frozenset({"boolean", "string", "number", "integer"})
DANGLING = ("$ref", "$defs", "discriminator", "definitions", "prefixItems", "anyOf", "allOf")


def problems(schema: dict[str, Any]) -> list[str]:
    """Every reason Foxglove (or the rules above) would reject `schema`, each naming the property's path."""
    out: list[str] = []
    if schema.get("$schema") != DRAFT_2020_12:
        out.append(f"$schema is {schema.get('$schema')!r}, not {DRAFT_2020_12!r}")
    _object(schema, "<root>", out)
    return out


def _object(schema: dict[str, Any], path: str, out: list[str]) -> None:
    if schema.get("type") != "object":
        out.append(f"{path}: expected type object, got {schema.get('type')!r}")
        return
    props = schema.get("properties")
    if not isinstance(props, dict):
        out.append(f"{path}: an object needs `properties` (may be empty)")
        return
    _common(schema, path, out)
    for name, field in props.items():
        _field(field, f"{path}.{name}" if path != "<root>" else name, out)


def _common(schema: dict[str, Any], path: str, out: list[str]) -> None:
    """Keywords Foxglove ignores but a standard validator would follow: nothing that points at nothing."""
    for key in DANGLING:
        if key in schema:
            out.append(f"{path}: keyword {key!r} (inline it or drop it)")
    if "enum" in schema and not _typed_enum(schema):
        out.append(f"{path}: an enum needs a `type` its values have")


def _typed_enum(schema: dict[str, Any]) -> bool:
    kinds: dict[str, type | tuple[type, ...]] = {"string": str, "integer": int, "number": (int, float), "boolean": bool}
    kind = kinds.get(schema.get("type", ""))
    return kind is not None and all(isinstance(v, kind) for v in schema["enum"])


def _field(field: Any, path: str, out: list[str]) -> None:
    if not isinstance(field, dict):
        out.append(f"{path}: a property's schema must be an object")
        return
    if isinstance(field.get("oneOf"), list):
        if not all(isinstance(alt, dict) and isinstance(alt.get("const"), (int, float)) and not isinstance(alt.get("const"), bool)
                   for alt in field["oneOf"]):
            out.append(f"{path}: oneOf alternatives must have number values")
        return
    kind = field.get("type")
    if kind == "object":
        _object(field, path, out)
    elif kind == "array":
        _common(field, path, out)
        _items(field.get("items"), path, out)
    elif kind in SCALARS:
        _common(field, path, out)
        _encoding(field, path, out, allow_base64=True)
    else:
        out.append(f"Unsupported type {kind!r} for {path}")


def _items(items: Any, path: str, out: list[str]) -> None:
    if not isinstance(items, dict):
        out.append(f"{path}: an array needs `items` with a type")
        return
    kind = items.get("type")
    if kind == "object":
        _object(items, f"{path}[]", out)
    elif kind in SCALARS:
        _common(items, f"{path}[]", out)
        _encoding(items, f"{path}[]", out, allow_base64=False)
    else:
        out.append(f"Unsupported type {kind!r} for array item {path}")


def _encoding(field: dict[str, Any], path: str, out: list[str], allow_base64: bool) -> None:
    enc = field.get("contentEncoding")
    if enc is not None and not (allow_base64 and enc == "base64" and field.get("type") == "string"):
        out.append(f"{path}: unsupported contentEncoding {enc!r}")
