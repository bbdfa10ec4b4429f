"""Messages every service answers without being asked to: health and self-description."""

from __future__ import annotations

from typing import Any

import msgspec


class HealthRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True):
    """Ask a service how it is."""


class Health(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True):
    """A service's process, uptime, methods, topics and what it sent to or lost for the recorder."""

    service: str
    pid: int
    uptime_s: float
    methods: list[str]
    topics: list[str]
    records_sent: int
    records_dropped: int
    extra: dict[str, Any] = {}
    instance: str = ""  # which replica answered (services hold one instance token each)
    healthy: bool = True
    problem: str = ""  # why it is not healthy (it cannot write its data, ...)
    records_waiting: int = 0  # held until a recorder listens


class SchemaRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True):
    """Ask for the JSON Schemas of one method (request and reply) or one published topic."""

    method: str | None = None
    topic: str | None = None


class SchemaReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True):
    """JSON Schemas (Foxglove-ready: top-level object, definitions inlined) and type names."""

    request: dict[str, Any] | None = None
    reply: dict[str, Any] | None = None
    message: dict[str, Any] | None = None
    names: list[str] = []
    idempotent: bool | None = None  # for a method: whether calling it twice has the effect of once (clients retry it)
    max_bytes: int | None = None  # for a method: the largest request it takes (larger: bad_request)
