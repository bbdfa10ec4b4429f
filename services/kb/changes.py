"""What each coordinator feedback changes in the store: the triples to delete and to insert.

Every individual a change names is checked first; an unknown one is refused (not_found)
before anything is written.
"""

from __future__ import annotations

import math

import msgspec
from pyoxigraph import Literal, NamedNode, Quad, Store, Triple

from services.kb import reads
from services.kb.errors import KbError, NoMap, RegionTaken, UnknownName
from services.kb.vocabulary import RDF_TYPE, ROBOT_NAME, individual, local_name, srs
from shared.messages.kb import Change, Delivered, Detected, Grasped, Moved, NotFound, OnTray, Reserve, Stands
from shared.outlines import outlines_region

Delta = tuple[list[Triple], list[Triple]]
_WHERE = ("aboveOf", "heldBy", "onTrayOf", "deliveredTo")
_POSITION = ("xCoord", "yCoord", "zCoord", "detected")
_RESERVED = ("reservedRegion", "reservedMargin")
_STANDS = ("xCoord", "yCoord")
GAP_TOLERANCE = 0.02
"""How much closer than the margin two reserved regions may come (m): the grounding keeps the margin to the box
around the other's region grown by it, which rounds the other's outline a little."""


def _require(store: Store, name: str, kinds: tuple[str, ...], what: str) -> NamedNode:
    if reads.kind_of(store, name) not in kinds:
        raise UnknownName(f"{name!r} is not a known {what} in map {reads.map_name(store)}")
    return individual(name)


def _current(store: Store, subject: NamedNode, predicates: tuple[str, ...]) -> list[Triple]:
    return [Triple(q.subject, q.predicate, q.object)
            for p in predicates for q in store.quads_for_pattern(subject, srs(p), None)]


def _position(node: NamedNode, x: float, y: float, z: float, detected: bool) -> list[Triple]:
    return [Triple(node, srs("xCoord"), Literal(float(x))), Triple(node, srs("yCoord"), Literal(float(y))),
            Triple(node, srs("zCoord"), Literal(float(z))), Triple(node, srs("detected"), Literal(detected))]


def _detected(store: Store, c: Detected) -> Delta:
    obj = _require(store, c.obj, ("GraspableObject",), "graspable object")
    ws = _require(store, c.workspace, ("FurniturePiece",), "furniture piece")
    deletes = _current(store, obj, _WHERE + _POSITION) + [Triple(obj, srs("notFoundOn"), ws)]
    return deletes, [Triple(obj, srs("aboveOf"), ws)] + _position(obj, c.x, c.y, c.z, True)


def _not_found(store: Store, c: NotFound) -> Delta:
    """Record the miss; if it was the believed workspace, move the estimate to the next candidate's
    surface centre, or (none left) keep the last position as a stale one with no workspace."""
    obj = _require(store, c.obj, ("GraspableObject",), "graspable object")
    ws = _require(store, c.workspace, ("FurniturePiece",), "furniture piece")
    info = reads.object_info(store, c.obj)
    inserts = [Triple(obj, srs("notFoundOn"), ws)]
    if info.parent != c.workspace:
        return [], inserts
    remaining = reads.workspaces(store, info, excluded=frozenset({c.workspace}))
    if not remaining:
        return _current(store, obj, ("aboveOf", "detected")), inserts + [Triple(obj, srs("detected"), Literal(False))]
    nxt = remaining[0].furniture
    return _current(store, obj, ("aboveOf",) + _POSITION), inserts + [Triple(obj, srs("aboveOf"), individual(nxt.name))] + \
        _position(obj, nxt.x, nxt.y, nxt.h + info.h / 2.0, False)


def _relocate(store: Store, name: str, predicate: str, target: NamedNode) -> Delta:
    obj = _require(store, name, ("GraspableObject",), "graspable object")
    return _current(store, obj, _WHERE), [Triple(obj, srs(predicate), target)]


def _moved(store: Store, c: Moved, robot: NamedNode) -> Delta:
    target = _require(store, c.to, ("NamedPlace", "FurniturePiece"), "place or furniture piece")
    return _current(store, robot, ("robotAt",)), [Triple(robot, srs("robotAt"), target)]


def _stands(store: Store, c: Stands, robot: NamedNode) -> Delta:
    if not (math.isfinite(c.x) and math.isfinite(c.y)):
        raise KbError("a robot stands at finite coordinates")
    return _current(store, robot, _STANDS), _standing(robot, c.x, c.y)


def _standing(robot: NamedNode, x: float, y: float) -> list[Triple]:
    return [Triple(robot, srs("xCoord"), Literal(float(x))), Triple(robot, srs("yCoord"), Literal(float(y)))]


def _reserve(store: Store, c: Reserve, robot: NamedNode) -> Delta:
    """Replace the robot's reserved region by `c.region` (none if empty), refused (RegionTaken, nothing written)
    when it comes within the margin (the larger of the two) of a region another robot reserved."""
    deletes = _current(store, robot, _RESERVED)
    if not c.parts:
        return deletes, []
    mine = outlines_region(c.parts, f"the region robot {local_name(robot)} reserves")
    for other in reads.robots(store):
        if other.reserved and individual(other.name) != robot:
            gap = mine.distance(outlines_region(other.reserved))
            if gap < max(c.margin, other.margin) - GAP_TOLERANCE:
                raise RegionTaken(f"the region comes within {gap:.2f} m of the one robot {other.name} is heading for "
                                  f"(it keeps {max(c.margin, other.margin):.2f} m)")
    return deletes, _reserved(robot, c)


def _reserved(robot: NamedNode, c: Reserve) -> list[Triple]:
    """The triples of the robot's reserved region: its outline (as JSON) and its margin."""
    return [Triple(robot, srs("reservedRegion"), Literal(msgspec.json.encode(c.parts).decode())),
            Triple(robot, srs("reservedMargin"), Literal(float(c.margin)))]


def _robot(store: Store, name: str) -> tuple[NamedNode, list[Triple]]:
    """The robot individual `name` names ("" the home's own) and the triple that makes a new one a Robot; a name
    the map uses for something else is refused."""
    if not name:
        return individual(ROBOT_NAME), []
    try:
        node = individual(name)
    except ValueError as exc:
        raise UnknownName(f"robot {name!r}: {exc}") from exc
    if reads.kind_of(store, name) is not None:
        raise UnknownName(f"robot {name!r}: the map {reads.map_name(store)} names something else so")
    return node, [] if Quad(node, RDF_TYPE, srs("Robot")) in store else [Triple(node, RDF_TYPE, srs("Robot"))]


def delta(store: Store, change: Change, robot_name: str = "") -> Delta:
    """The triples `change` (by robot `robot_name`, "" the home's own) removes and adds, given the store's content."""
    robot, new = _robot(store, robot_name)
    match change:
        case Detected():
            deletes, inserts = _detected(store, change)
        case NotFound():
            deletes, inserts = _not_found(store, change)
        case Grasped(obj=name):
            deletes, inserts = _relocate(store, name, "heldBy", robot)
        case OnTray(obj=name):
            deletes, inserts = _relocate(store, name, "onTrayOf", robot)
        case Delivered(obj=name):
            deletes, inserts = _relocate(store, name, "deliveredTo", _require(store, "order", ("NamedPlace",), "place"))
        case Moved():
            deletes, inserts = _moved(store, change, robot)
        case Stands():
            deletes, inserts = _stands(store, change, robot)
        case Reserve():
            deletes, inserts = _reserve(store, change, robot)
    return deletes, new + inserts


def kept_robots(store: Store, but: str, fresh: list[Triple]) -> list[Triple]:
    """`fresh` (a reset's triples) with every fleet robot of `store` other than `but` and the home's own kept: its
    type, where it is (if `fresh` has that place), what it holds (those of `fresh`'s objects) and, on the same map,
    the region it is heading for and where it stands, so one robot's reset leaves the others as they were."""
    try:
        kept = [r for r in reads.robots(store) if r.name not in (but, ROBOT_NAME)]
    except NoMap:
        return fresh
    named = {local_name(t.subject) for t in fresh if t.predicate == RDF_TYPE}
    holds = [Triple(individual(o), srs(p), individual(r.name)) for r in kept
             for p, objs in (("heldBy", r.holding), ("onTrayOf", r.tray)) for o in objs if o in named]
    moved, where = {t.subject for t in holds}, {srs(p) for p in _WHERE}
    out = [t for t in fresh if not (t.subject in moved and t.predicate in where)] + holds
    same_map = any(t.predicate == srs("mapName") and Literal(reads.map_name(store)) == t.object for t in fresh)
    for r in kept:
        node = individual(r.name)
        out.append(Triple(node, RDF_TYPE, srs("Robot")))
        if r.at and r.at in named:
            out.append(Triple(node, srs("robotAt"), individual(r.at)))
        if r.reserved and same_map:
            out += _reserved(node, Reserve(r.reserved, r.margin))
        if r.stands is not None and same_map:
            out += _standing(node, r.stands.x, r.stands.y)
    return out
