"""The schema of a publication, asked of the service that publishes it: what the recorder writes for a topic's
channel and what `srs view` advertises to Foxglove. Foxglove's own types keep their names (foxglove.SceneUpdate);
the others are srs.<service>.<Type>; a service that does not answer gets a generic object schema."""

from __future__ import annotations

import logging
from typing import Any

from shared.keys import PREFIX
from shared.messages.backbone import SchemaReply, SchemaRequest
from shared.recording.schema import ANY_OBJECT
from shared.recording.schema_rules import DRAFT_2020_12
from shared.rpc import Client, RpcError

log = logging.getLogger(__name__)
GENERIC_MESSAGE = {"$schema": DRAFT_2020_12, **ANY_OBJECT}


def topic_schema(client: Client, key: str, timeout: float) -> tuple[str, dict[str, Any]]:
    """(schema name, JSON Schema) of the publications on `key` (srs/v1/<service>/<topic>)."""
    service, _, topic = key.removeprefix(PREFIX + "/").partition("/")
    got: SchemaReply | None = None
    if topic:
        try:
            got = client.call(service, "_schema", SchemaRequest(topic=topic), SchemaReply, timeout=timeout)
        except RpcError as exc:
            log.info("no schema from %s for %s (%s); using a generic one", service, topic, exc.message)
    name = got.names[0] if got and got.names else "message"
    qualified = name if "." in name else f"srs.{service}.{name}"
    return qualified, (got.message if got and got.message else GENERIC_MESSAGE)
