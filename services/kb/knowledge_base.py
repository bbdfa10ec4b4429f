"""The semantic knowledge base core (no Zenoh): a pyoxigraph store on disk answering the kb methods.

All reads and writes take one lock, so each answer sees one state and updates are serialised;
a write is acknowledged only after it is in the store's synced write-ahead log; reads go to
the in-memory mirror (see durable_store). The `version`
counts accepted changes (resets included) and is stored with them.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pyoxigraph import Literal, RdfFormat, Triple

from services.kb import changes, reads
from services.kb.durable_store import DurableStore
from services.kb.errors import CannotWrite, KbError
from services.kb.facts import facts
from services.kb.semantic_map import map_triples, ontology_triples
from services.kb.sparql_sandbox import Snapshot, SparqlSandbox
from services.kb.vocabulary import KB_NAME, srs, text
from shared.environment import load_environment
from shared.geometry import Point2
from shared.messages.kb import (
    Change,
    FactsReply,
    KbEvent,
    ObjectInfo,
    ObjectsReply,
    PlacesReply,
    Reset,
    ResetReply,
    RobotsReply,
    SparqlReply,
    SpatialInfoReply,
    UpdateReply,
    WorkspaceReply,
)


def _data_block(triples: list[Triple]) -> str:
    return " ".join(f"{t} ." for t in triples)


def _version_triple(version: int) -> Triple:
    return Triple(srs(KB_NAME), srs("version"), Literal(version))


class KnowledgeBase:
    """The KB over the store directory `path`; `on_change` sees every accepted change, in version order."""

    def __init__(self, path: Path, on_change: Callable[[KbEvent], None] | None = None,
                 sparql_timeout_s: float = 2.0, sparql_row_cap: int = 10_000) -> None:
        self._data = DurableStore(path)
        self._store = self._data.memory
        self._lock = threading.Lock()
        self._on_change = on_change
        self._sandbox = SparqlSandbox(sparql_timeout_s, sparql_row_cap)
        self._snapshot: Snapshot | None = None
        self.version = self._stored_version()

    def _stored_version(self) -> int:
        stored = list(self._store.quads_for_pattern(srs(KB_NAME), srs("version"), None))
        return int(text(stored[0].object)) if stored else 0

    @property
    def problem(self) -> str | None:
        """Why the KB cannot write now (a full disk), or None."""
        return self._data.problem

    def _writable(self) -> None:
        """Before a write (caller holds the lock): after a failed one, reopen the store and take its state."""
        if self._data.problem is None:
            return
        try:
            self._data.reopen()
        except OSError as exc:
            raise CannotWrite(f"the KB cannot write: {exc}") from exc
        self.version = self._stored_version()
        self._snapshot = None

    def close(self) -> None:
        """Stop the query process and release the store."""
        self._sandbox.close()
        with self._lock:
            del self._store
            self._data.close()

    def is_empty(self) -> bool:
        """True until the first reset."""
        with self._lock:
            return len(self._store) == 0

    def _commit(self, update: str, change: Change | Reset) -> int:
        """Apply `update` with the version bump, sync it, tell `on_change`; caller holds the lock."""
        version = self.version + 1
        try:
            self._data.apply(
                f"DELETE DATA {{ {_version_triple(self.version)} . }} ; "
                f"{update} ; INSERT DATA {{ {_version_triple(version)} . }}"
            )
        except OSError as exc:
            raise CannotWrite(f"the KB cannot write (nothing was changed): {exc}") from exc
        self.version = version
        if self._on_change is not None:
            self._on_change(KbEvent(version, change))
        return version

    def reset(self, request: Reset) -> ResetReply:
        """Replace everything with the ontology and map `request.map`, its objects (or `request.objects`), robot at
        home; the fleet's other robots than `request.robot` keep where they are and what they hold."""
        try:
            env = load_environment(request.map)
            objects = env.objects if request.objects is None else request.objects
            triples = list(ontology_triples()) + map_triples(env, objects)
        except (KeyError, ValueError) as exc:
            raise KbError(str(exc).strip('"')) from exc
        with self._lock:
            self._writable()
            triples = changes.kept_robots(self._store, request.robot, triples)
            version = self._commit(f"CLEAR ALL ; INSERT DATA {{ {_data_block(triples)} }}", request)
        return ResetReply(map=env.name, furniture=len(env.furniture), objects=len(objects), version=version)

    def update(self, change: Change, robot: str = "") -> UpdateReply:
        """Apply one coordinator feedback (of robot `robot`, "" the home's own); refused with not_found (and nothing
        written) if it names an unknown individual."""
        with self._lock:
            self._writable()
            reads.map_name(self._store)
            deletes, inserts = changes.delta(self._store, change, robot)
            return UpdateReply(self._commit(
                f"DELETE DATA {{ {_data_block(deletes)} }} ; INSERT DATA {{ {_data_block(inserts)} }}", change
            ))

    def location_of(self, obj: str) -> ObjectInfo:
        """Where the KB believes `obj` is (possibly an estimate: see `detected`)."""
        with self._lock:
            return reads.object_info(self._store, obj)

    def spatial_info_of(self, furniture: str | None = None) -> SpatialInfoReply:
        """One furniture piece or all of them, with the map's walls and cylinders."""
        with self._lock:
            return SpatialInfoReply(map=reads.map_name(self._store), furniture=reads.furniture(self._store, furniture),
                                    walls=reads.walls(self._store), cylinders=reads.cylinders(self._store))

    def workspace_of(self, obj: str) -> WorkspaceReply:
        """The candidate workspaces of `obj`, the believed one first, then by likelihood."""
        with self._lock:
            return WorkspaceReply(obj, reads.workspaces(self._store, reads.object_info(self._store, obj)))

    def objects(self) -> ObjectsReply:
        """Every graspable object."""
        with self._lock:
            reads.map_name(self._store)
            return ObjectsReply(reads.objects(self._store))

    def places(self) -> PlacesReply:
        """The named places and where the robot is."""
        with self._lock:
            return PlacesReply(reads.places(self._store), reads.robot_at(self._store))

    def robots(self) -> RobotsReply:
        """Where each robot is and what it holds."""
        with self._lock:
            return RobotsReply(reads.robots(self._store))

    def facts(self, obj: str | None = None) -> FactsReply:
        """The planner's initial state, for all items or only `obj`."""
        with self._lock:
            items = [reads.object_info(self._store, obj)] if obj is not None else reads.objects(self._store)
            candidates = {i.name: [w.furniture.name for w in reads.workspaces(self._store, i)] for i in items}
            pieces, places = reads.furniture(self._store), reads.places(self._store)
            positions = {f.name: Point2(f.x, f.y) for f in pieces} | {p.name: Point2(p.x, p.y) for p in places}
            return facts(items, candidates, [f.name for f in pieces], [p.name for p in places], reads.robot_at(self._store), positions)

    def sparql_snapshot(self) -> Snapshot:
        """(version, N-Quads dump) of the current state, cached until the next change."""
        with self._lock:
            if self._snapshot is None or self._snapshot[0] != self.version:
                dump = self._store.dump(format=RdfFormat.N_QUADS)
                assert dump is not None  # dump() without an output returns the bytes
                self._snapshot = (self.version, dump)
            return self._snapshot

    def sparql(self, query: str, max_rows: int, deadline: float | None = None) -> SparqlReply:
        """A read-only SELECT/ASK with row and time caps; `deadline` (time.monotonic()): when the caller gives up."""
        return self._sandbox.run(query, max_rows, self.sparql_snapshot(), deadline)

    def sparql_status(self) -> dict[str, Any]:
        """The query processes: started, stopped, loads of the store on a query's path, pids (see SandboxStats)."""
        return self._sandbox.status()
