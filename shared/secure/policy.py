"""The router's access control, generated from one table (shared/secure/policy.toml): default deny;
each identity (certificate common name) gets exactly the message kinds and keys its row lists.

What a row's verbs mean in Zenoh messages, seen at the router (ingress: from that identity's session,
egress: towards it); each verb also lets through the declarations and replies its exchange needs.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shared.keys import ALIVE_PREFIX, INSTANCE_PREFIX

POLICY_FILE = Path(__file__).with_name("policy.toml")
VERBS = ("serve", "call", "publish", "subscribe", "alive", "watch")
# verb -> [(flow, messages)]
_MESSAGES: dict[str, list[tuple[str, list[str]]]] = {
    "serve": [("ingress", ["declare_queryable", "reply"]), ("egress", ["query"])],
    "call": [("ingress", ["query"]), ("egress", ["reply", "declare_queryable"])],
    "publish": [("ingress", ["put", "delete"])],
    "subscribe": [("ingress", ["declare_subscriber"]), ("egress", ["put", "delete"])],
    "alive": [("ingress", ["liveliness_token"])],
    "watch": [("ingress", ["declare_liveliness_subscriber", "liveliness_query"]), ("egress", ["liveliness_token", "reply"])],
}


_ALL = ["put", "delete", "declare_subscriber", "query", "declare_queryable", "reply", "liveliness_token",
        "declare_liveliness_subscriber", "liveliness_query"]


@dataclass(frozen=True)
class Row:
    """What one identity may do: verb -> key expressions."""

    name: str
    kind: str
    grants: dict[str, list[str]]


def load(path: Path = POLICY_FILE) -> list[Row]:
    """The table's rows, service defaults merged in and `{name}` filled."""
    data = tomllib.loads(path.read_text())
    defaults = data.get("service", {})
    rows = []
    for name, spec in data["identity"].items():
        kind = spec.get("kind", "client")
        grants = {}
        for verb in VERBS:
            keys = (defaults.get(verb, []) if kind == "service" else []) + spec.get(verb, [])
            if keys:
                grants[verb] = [k.replace("{name}", name) for k in keys]
        rows.append(Row(name, kind, grants))
    return rows


def digest(path: Path = POLICY_FILE) -> str:
    """SHA-256 of the table file: what the MCAP metadata records, so a log says which policy ran."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def access_control(rows: list[Row]) -> dict[str, Any]:
    """The Zenoh `access_control` section: default deny, one subject per identity, one rule per grant."""
    rules, subjects, policies = [], [], []
    for row in rows:
        subjects.append({"id": f"cn:{row.name}", "cert_common_names": [row.name]})
        ids = []
        for verb, keys in row.grants.items():
            for flow, messages in _MESSAGES[verb]:
                rid = f"{row.name}:{verb}:{flow}"
                rules.append({"id": rid, "permission": "allow", "flows": [flow], "messages": messages, "key_exprs": keys})
                ids.append(rid)
        # A publisher must see the subscriptions that match its keys, or it sends nothing (Zenoh filters writes at the
        # source). The router checks a forwarded declaration by inclusion: `srs-rec/v1/kb` does not include the
        # recorder's `srs-rec/v1/**`, so a grant on the publisher's own keys would hide it. Seeing any subscription's
        # key is harmless (it carries no data), so publishers may see them all.
        if "publish" in row.grants:
            rid = f"{row.name}:publish:matching"
            rules.append({"id": rid, "permission": "allow", "flows": ["egress"], "messages": ["declare_subscriber"],
                          "key_exprs": ["**"]})
            ids.append(rid)
        policies.append({"id": f"policy:{row.name}", "rules": ids, "subjects": [f"cn:{row.name}"]})
    # A peer router (the other host of a two-host deployment) enforces this same table on its own clients. `**`
    # matches no verbatim chunk, so the liveliness keys (@srs/...) are named, or no token crosses between routers.
    subjects.append({"id": "cn:router", "cert_common_names": ["router"]})
    rules.append({"id": "router:all", "permission": "allow", "flows": ["ingress", "egress"], "messages": _ALL,
                  "key_exprs": ["**", f"{ALIVE_PREFIX}/**", f"{INSTANCE_PREFIX}/**"]})
    policies.append({"id": "policy:router", "rules": ["router:all"], "subjects": ["cn:router"]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects, "policies": policies}


def identities(rows: list[Row]) -> list[str]:
    """Every identity the table names (those `srs secure init` makes credentials for), router first."""
    return ["router", *(r.name for r in rows)]


def markdown(rows: list[Row]) -> str:
    """The table as the README shows it."""
    lines = ["| identity (CN) | " + " | ".join(VERBS) + " |", "|---|" + "---|" * len(VERBS)]
    for r in rows:
        cells = ["<br>".join(f"`{k}`" for k in r.grants.get(v, [])) for v in VERBS]
        lines.append(f"| `{r.name}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def as_json(rows: list[Row]) -> str:
    """The generated access_control section as JSON (for `srs secure table --zenoh` and a compose router)."""
    return json.dumps(access_control(rows), indent=2)
