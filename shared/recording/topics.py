"""The schema of a publication, asked of the service that publishes it: what the recorder writes for a topic's
channel and what `srs view` advertises to Foxglove. Foxglove's own types keep their names (foxglove.SceneUpdate);
the others are srs.<service>.<Type>; a service that does not answer gets a generic object schema. A robot's own
service carries the robot's name as a second chunk (srs/v1/sim/r1/world is sim/r1's "world")."""

from __future__ import annotations

import logging
import time
from typing import Any

import zenoh

from shared.keys import PREFIX
from shared.liveliness import alive_services
from shared.messages.backbone import SchemaReply, SchemaRequest
from shared.recording.schema import ANY_OBJECT
from shared.recording.schema_rules import DRAFT_2020_12
from shared.rpc import Client, RpcError

log = logging.getLogger(__name__)
GENERIC_MESSAGE = {"$schema": DRAFT_2020_12, **ANY_OBJECT}


def split_topic(session: zenoh.Session, key: str, timeout: float) -> tuple[str, str]:
    """(service, topic) of a publication key: srs/v1/sim/r1/world is robot r1's sim/r1 publishing "world" when
    sim/r1 holds its liveliness token, else sim's "r1/world" (a topic path such as viz/robot); waits up to `timeout`
    for either to be alive, then takes the first chunk."""
    parts = key.removeprefix(PREFIX + "/").split("/")
    plain = parts[0], "/".join(parts[1:])
    if len(parts) < 3:
        return plain
    named = "/".join(parts[:2]), "/".join(parts[2:])
    deadline = time.monotonic() + timeout
    while True:
        alive = alive_services(session)
        if named[0] in alive:
            return named
        if plain[0] in alive or time.monotonic() >= deadline:
            return plain
        time.sleep(0.05)


def topic_schema(client: Client, key: str, timeout: float) -> tuple[str, dict[str, Any]]:
    """(schema name, JSON Schema) of the publications on `key` (srs/v1/<service>[/<robot>]/<topic>)."""
    service, topic = split_topic(client.session, key, timeout)
    got: SchemaReply | None = None
    if topic:
        try:
            got = client.call(service, "_schema", SchemaRequest(topic=topic), SchemaReply, timeout=timeout)
        except RpcError as exc:
            log.info("no schema from %s for %s (%s); using a generic one", service, topic, exc.message)
    name = got.names[0] if got and got.names else "message"
    qualified = name if "." in name else f"srs.{service.partition('/')[0]}.{name}"  # every robot's sim: srs.sim.SimState
    return qualified, (got.message if got and got.message else GENERIC_MESSAGE)
