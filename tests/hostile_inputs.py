"""Hostile requests for one method, made from its published JSON Schema: hypothesis strategies for values the
schema describes (with realistic names and numbers mixed with extreme ones), and the classics that no schema
describes (invalid JSON, wrong types, missing and extra fields, 1e308, -0, huge strings and arrays, 10,000-deep
nesting, unknown names, binary garbage). The schemas are those `_schema` publishes (shared/recording/schema.py):
objects, arrays, strings, numbers, integers, booleans, enums and `oneOf` of constants."""

from __future__ import annotations

import json
import random
from typing import Any

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

Schema = dict[str, Any]
DEPTH = 10_000
WRONG_VALUES: list[Any] = [None, True, 0, -1, 2**64, "x", [], {}, 1e308, -1e308, -0.0, 1.5e6, "NoSuchThing", [[[]]]]


def _json_values() -> st.SearchStrategy[Any]:
    """Any small JSON value."""
    scalars = st.none() | st.booleans() | st.integers(-1000, 1000) | st.floats(allow_nan=False, allow_infinity=False) \
        | st.text(max_size=12)
    return st.recursive(scalars, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner,
                                                                                           max_size=3), max_leaves=8)


def values(schema: Schema, names: list[str]) -> st.SearchStrategy[Any]:
    """Values as `schema` describes them; strings often one of `names` (objects, places, maps the system knows),
    so that some requests get past validation into the service's own code."""
    if "enum" in schema:
        return st.sampled_from(schema["enum"])
    if "oneOf" in schema:
        return st.sampled_from([alt["const"] for alt in schema["oneOf"] if "const" in alt])
    kind = schema.get("type")
    if isinstance(kind, list):
        return st.one_of([values({**schema, "type": k}, names) for k in kind])
    if kind == "object":
        props: dict[str, Schema] = schema.get("properties", {})
        required = set(schema.get("required", []))
        fixed = {k: values(v, names) for k, v in props.items() if k in required}
        optional = {k: values(v, names) for k, v in props.items() if k not in required}
        if not props and schema.get("additionalProperties", True) is not False:
            return st.dictionaries(st.text(max_size=8), _json_values(), max_size=3)
        return st.fixed_dictionaries(fixed, optional=optional)
    if kind == "array":
        least = schema.get("minItems", 0)
        return st.lists(values(schema.get("items", {}), names), min_size=least,
                        max_size=min(schema.get("maxItems", least + 4), least + 4))
    if kind == "string":
        return st.sampled_from(names) | st.text(max_size=24)
    if kind == "number":
        low, high = schema.get("minimum"), schema.get("maximum")
        return st.floats(low if low is not None else -20.0, high if high is not None else 20.0) \
            | st.floats(allow_nan=False, allow_infinity=False) | st.just(-0.0)
    if kind == "integer":
        return st.integers(schema.get("minimum", -5), schema.get("maximum", 100)) | st.integers()
    if kind == "boolean":
        return st.booleans()
    if kind == "null":
        return st.none()
    return _json_values()


def _with_extra_fields(schema: Schema, names: list[str]) -> st.SearchStrategy[Any]:
    """Objects as the schema describes them, plus fields it does not name."""
    extra = st.dictionaries(st.text(min_size=1, max_size=8), _json_values(), min_size=1, max_size=2)
    return st.builds(lambda value, more: {**more, **value} if isinstance(value, dict) else value,
                     values(schema, names), extra)


def generated(schema: Schema, names: list[str], count: int, batch: int = 10) -> list[bytes]:
    """About `count` requests drawn by hypothesis from the schema's values, as JSON (drawn `batch` to an example:
    hypothesis's cost is per example)."""
    found: list[bytes] = []

    @settings(max_examples=-(-count // batch), database=None, phases=[Phase.generate], deadline=None,
              suppress_health_check=list(HealthCheck))
    @given(st.lists(values(schema, names) | _with_extra_fields(schema, names), min_size=batch, max_size=batch))
    def collect(drawn: list[Any]) -> None:
        found.extend(json.dumps(value).encode() for value in drawn)

    collect()
    return found


def minimal(schema: Schema, names: list[str]) -> Any:
    """The plainest value the schema allows (required fields only), the base the classics alter."""
    if "enum" in schema:
        return schema["enum"][0]
    if "oneOf" in schema:
        return schema["oneOf"][0].get("const")
    kind = schema.get("type")
    if kind == "object":
        props = schema.get("properties", {})
        return {k: minimal(props[k], names) for k in schema.get("required", []) if k in props}
    if kind == "array":
        return [minimal(schema.get("items", {}), names)] * schema.get("minItems", 0)
    if kind == "string":
        return names[0]
    if kind == "number":
        return float(schema.get("minimum", 0.0))
    if kind == "integer":
        return max(0, schema.get("minimum", 0))
    if kind == "boolean":
        return False
    return None


def deep_array(depth: int = DEPTH) -> str:
    return "[" * depth + "]" * depth


def deep_object(depth: int = DEPTH) -> str:
    return '{"a":' * depth + "1" + "}" * depth


INVALID_JSON = [b"", b"{", b"}", b"{]", b"nul", b"{'a': 1}", b'{"a":}', b'{"a" 1}', b"{} {}", b'{"a":1,}',
                b'{"x": NaN}', b'{"x": Infinity}', b'{"x": -Infinity}', b"\xef\xbb\xbf{}", b'{"\xff": 1}',
                b'{"a": "\\ud800"}', b"{\x00}", b'{"a": 1e99999}', b'{"a": 01}', b'{"a": .5}']
TOP_LEVEL = [b"null", b"0", b"-0", b"-0.0", b"1e308", b"-1e308", b'"text"', b"[]", b"true", b"[{}]",
             deep_array().encode(), deep_object().encode()]


def classics(schema: Schema, max_bytes: int, names: list[str], seed: int) -> list[bytes]:
    """The hand-made hostile requests for a method with this request schema and size limit."""
    rng = random.Random(seed)
    out = list(INVALID_JSON) + list(TOP_LEVEL)
    out += [rng.randbytes(n) for n in (1, 3, 17, 64, 300, 1000, 4096, 20_000)]
    out.append(b'{"x": "' + b"a" * max_bytes + b'"}')  # one byte past the limit, and more
    base = minimal(schema, names)
    if not isinstance(base, dict):
        return out
    out.append(json.dumps(base).encode())
    out.append(json.dumps({**base, "unexpected_field": 1}).encode())
    for name in base:
        out.append(json.dumps({k: v for k, v in base.items() if k != name}).encode())  # a required field missing
    fit = max_bytes - len(json.dumps(base)) - 64  # a value that just fits the limit
    for i, name in enumerate(schema.get("properties", {})):
        big = fit if i == 0 else min(fit, 10_000)
        for wrong in [*WRONG_VALUES, "s" * big, [0] * (big // 2), [1.5] * (big // 4)]:
            out.append(json.dumps({**base, name: wrong}).encode())
        out.append(json.dumps(base)[:-1].encode() + (", " if base else "").encode() + f'"{name}": {deep_array()}}}'.encode())
        out.append(json.dumps(base)[:-1].encode() + (", " if base else "").encode() + f'"{name}": {deep_object()}}}'.encode())
        out.append(f'{{"{name}": 1, "{name}": "twice"}}'.encode())
    return out
