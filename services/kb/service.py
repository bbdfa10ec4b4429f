"""The kb service on the backbone: the KnowledgeBase core behind the `srs/v1/kb/<method>` queryables.

Options (KbOptions): store (directory; default <data_dir>/store), map (loaded when the store is empty;
default ipa-kitchen), sparql_timeout (CPU seconds of the query process, default 2), sparql_rows (row cap, default 10000).
Every accepted change is published on `srs/v1/kb/events`. `_health` tells about the SPARQL query processes
under extra["sparql"] (services.kb.sparql_sandbox.SandboxStats).
"""

from __future__ import annotations

from pathlib import Path

import msgspec

from services.kb.knowledge_base import KnowledgeBase
from shared.messages.kb import (
    FactsReply,
    FactsRequest,
    KbEvent,
    LocationRequest,
    ObjectInfo,
    ObjectsReply,
    ObjectsRequest,
    PlacesReply,
    PlacesRequest,
    Reset,
    ResetReply,
    RobotsReply,
    RobotsRequest,
    SparqlReply,
    SparqlRequest,
    SpatialInfoReply,
    SpatialInfoRequest,
    UpdateReply,
    UpdateRequest,
    WorkspaceReply,
    WorkspaceRequest,
)
from shared.rpc import MAX_REQUEST_BYTES, call_deadline
from shared.service import ServiceContext

SPARQL_BACKLOG = 4  # SPARQL calls that may wait for the query process; more are refused `unavailable`


class KbOptions(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """What `--option` may set on the kb service."""

    store: str = ""
    """Directory of the durable store ('' : <data_dir>/store)."""
    map: str = "ipa-kitchen"
    """The map loaded into an empty store."""
    sparql_timeout: float = 2.0
    """Seconds a SPARQL query may run."""
    sparql_rows: int = 10_000
    """Rows a SPARQL answer holds at most."""


def build(ctx: ServiceContext) -> None:
    """Open (or create) the store, load the default map into an empty one, register the methods."""
    options = ctx.typed_options(KbOptions)
    ctx.declare_topic("events", KbEvent)
    kb = KnowledgeBase(
        Path(options.store) if options.store else ctx.data_dir / "store",
        on_change=lambda event: ctx.publish("events", event),
        sparql_timeout_s=options.sparql_timeout,
        sparql_row_cap=options.sparql_rows,
    )
    ctx.on_close(kb.close)
    ctx.health_problem = lambda: kb.problem
    ctx.health_extra = lambda: {"sparql": kb.sparql_status()}
    if kb.is_empty():
        kb.reset(Reset(options.map))
    add = ctx.server.add  # every method is idempotent: reads, and changes that set a state (twice = once)
    add("location_of", LocationRequest, ObjectInfo, lambda r: kb.location_of(r.obj), idempotent=True)
    add("spatial_info_of", SpatialInfoRequest, SpatialInfoReply, lambda r: kb.spatial_info_of(r.furniture), idempotent=True)
    add("workspace_of", WorkspaceRequest, WorkspaceReply, lambda r: kb.workspace_of(r.obj), idempotent=True)
    add("objects", ObjectsRequest, ObjectsReply, lambda r: kb.objects(), idempotent=True)
    add("places", PlacesRequest, PlacesReply, lambda r: kb.places(), idempotent=True)
    add("facts", FactsRequest, FactsReply, lambda r: kb.facts(r.obj), idempotent=True)
    add("update", UpdateRequest, UpdateReply, lambda r: kb.update(r.change, r.robot), idempotent=True)
    add("robots", RobotsRequest, RobotsReply, lambda r: kb.robots(), idempotent=True)
    ctx.server.add_lane("sparql", workers=1, backlog=SPARQL_BACKLOG)  # one query process: location reads never wait on it
    add("sparql", SparqlRequest, SparqlReply, lambda r: kb.sparql(r.query, r.max_rows, call_deadline()), idempotent=True,
        lane="sparql")
    add("reset", Reset, ResetReply, kb.reset, idempotent=True, max_bytes=MAX_REQUEST_BYTES)  # a scenario's objects
