"""The rules of Foxglove's JSON Schema parser (shared/recording/schema_rules.py) and the post-processing that makes
msgspec's schemas pass them while every message stays valid (shared/recording/schema.py)."""

from __future__ import annotations

from typing import Literal

import msgspec
import pytest
from jsonschema import Draft202012Validator

from shared.recording.schema import foxglove_schema
from shared.recording.schema_rules import DRAFT_2020_12, problems


class Leaf(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, tag_field="kind", tag="leaf"):
    """A tagged variant."""

    x: float


class Other(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, tag_field="kind", tag="other"):
    """Another tagged variant."""

    name: str


class Everything(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True):
    """One of each shape msgspec writes that Foxglove rejects as written."""

    mode: Literal["a", "b"]
    band: tuple[float, float]
    change: Leaf | Other
    maybe: Leaf | None = None
    count: int | None = None
    extra: dict[str, float] = {}


def schema(props: dict) -> dict:
    return {"$schema": DRAFT_2020_12, "type": "object", "properties": props}


@pytest.mark.parametrize(("props", "reason"), [
    ({"x": {"anyOf": [{"type": "number"}, {"type": "null"}]}}, "Unsupported type None for x"),
    ({"e": {"enum": ["a", "b"]}}, "Unsupported type None for e"),
    ({"t": {"type": "array", "prefixItems": [{"type": "number"}], "items": False}}, "t: an array needs `items` with a type"),
    ({"n": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}}}, "Unsupported type 'array' for array item n"),
    ({"o": {"type": "object"}}, "o: an object needs `properties` (may be empty)"),
    ({"k": {"oneOf": [{"const": "a"}]}}, "k: oneOf alternatives must have number values"),
    ({"s": {"type": "string", "contentEncoding": "hex"}}, "s: unsupported contentEncoding 'hex'"),
    ({"d": {"type": "object", "properties": {}, "discriminator": {"propertyName": "kind"}}}, "d: keyword 'discriminator' (inline it or drop it)"),
])
def test_the_rules_reject_what_foxglove_rejects(props: dict, reason: str) -> None:
    assert reason in problems(schema(props))


def test_the_rules_accept_foxglove_shapes_and_want_the_draft() -> None:
    ok = schema({"level": {"oneOf": [{"title": "INFO", "const": 2}]}, "data": {"type": "string", "contentEncoding": "base64"},
                 "xs": {"type": "array", "items": {"type": "object", "properties": {"x": {"type": "number"}}}}})
    assert problems(ok) == []
    assert problems({k: v for k, v in ok.items() if k != "$schema"}) == [f"$schema is None, not {DRAFT_2020_12!r}"]


def test_msgspec_schemas_pass_the_rules_and_messages_stay_valid() -> None:
    out = foxglove_schema(Everything)
    assert problems(out) == []
    props = out["properties"]
    assert props["mode"] == {"type": "string", "enum": ["a", "b"]}
    assert props["band"]["items"] == {"type": "number"} and props["maybe"]["type"] == "object"
    assert set(props["change"]["properties"]) == {"kind", "x", "name"} and props["change"]["required"] == ["kind"]
    validator = Draft202012Validator(out)
    for msg in (Everything("a", (1.0, 2.0), Leaf(1.0)), Everything("b", (0.0, 0.0), Other("n"), Leaf(2.0), 3, {"q": 1.0})):
        validator.validate(msgspec.json.decode(msgspec.json.encode(msg)))
    assert b"null" not in msgspec.json.encode(Everything("a", (1.0, 2.0), Leaf(1.0)))
    assert not validator.is_valid({"mode": "c", "band": [1.0, 2.0], "change": {"kind": "leaf", "x": 1.0}})
