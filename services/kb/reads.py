"""Reads over the KB store: individuals by one index scan each, joins (obstacles, likelihoods) by SPARQL."""

from __future__ import annotations

import msgspec
from pyoxigraph import NamedNode, Quad, QuerySolution, QuerySolutions, Store, Variable

from services.kb.errors import NoMap, UnknownName
from services.kb.vocabulary import KB_NAME, PREFIXES, RDF_TYPE, ROBOT_NAME, AnyTerm, individual, local_name, srs, text
from shared.environment import Furniture, Place
from shared.geometry import Cylinder, Outline, Point2, Point3D, Wall
from shared.messages.kb import ObjectInfo, ObjectStatus, RobotState, Workspace

Term = AnyTerm
_NO_MAP = "the KB holds no map yet; call reset(map)"
_PROLOGUE = "".join(f"PREFIX {k}: <{v}>\n" for k, v in PREFIXES.items())

_WALLS = _PROLOGUE + """
SELECT ?ax ?ay ?bx ?by WHERE {
  ?wall a srs:Wall ; srs:index ?i ; srs:startX ?ax ; srs:startY ?ay ; srs:endX ?bx ; srs:endY ?by .
} ORDER BY ?i"""

_CYLINDERS = _PROLOGUE + """
SELECT ?x ?y ?r WHERE {
  ?c a srs:CylindricalObstacle ; srs:index ?i ; srs:xCoord ?x ; srs:yCoord ?y ; srs:radius ?r .
} ORDER BY ?i"""

_LIKELIHOODS = _PROLOGUE + """
SELECT ?o ?ws (MAX(?p) AS ?likelihood) WHERE {
  ?o a ?c . ?c srs:likelyStoredAt ?s . ?s srs:furnitureClass ?fc ; srs:likelihood ?p .
  ?ws a ?fc .
} GROUP BY ?o ?ws"""


def _name(solution: QuerySolution, var: str) -> str:
    term = solution[var]
    return local_name(term) if term is not None else ""


def _num(solution: QuerySolution, var: str) -> float:
    return float(text(solution[var]))


def _select(store: Store, query: str, **bound: NamedNode) -> list[QuerySolution]:
    solutions = store.query(query, substitutions={Variable(k): v for k, v in bound.items()})
    assert isinstance(solutions, QuerySolutions), "a SELECT query"
    return list(solutions)


def map_name(store: Store) -> str:
    """The name of the loaded map; 'unavailable' if the KB was never reset."""
    for q in store.quads_for_pattern(srs(KB_NAME), srs("mapName"), None):
        return text(q.object)
    raise NoMap(_NO_MAP)


def kind_of(store: Store, name: str) -> str | None:
    """'GraspableObject', 'FurniturePiece' or 'NamedPlace' for a known individual, else None."""
    try:
        node = individual(name)
    except ValueError:
        return None
    for kind in ("GraspableObject", "FurniturePiece", "NamedPlace"):
        if Quad(node, RDF_TYPE, srs(kind)) in store:
            return kind
    return None


def _properties(store: Store, node: NamedNode) -> dict[str, list[Term]]:
    """Every statement about `node` in one index scan, by predicate local name ('type' for rdf:type)."""
    props: dict[str, list[Term]] = {}
    for q in store.quads_for_pattern(node, None, None):
        props.setdefault(local_name(q.predicate), []).append(q.object)
    return props


def _nodes_of(store: Store, cls: str) -> list[NamedNode]:
    return [q.subject for q in store.quads_for_pattern(None, RDF_TYPE, srs(cls)) if isinstance(q.subject, NamedNode)]


def _one(props: dict[str, list[Term]], key: str) -> float:
    return float(text(props[key][0]))


def _status(props: dict[str, list[Term]]) -> ObjectStatus:
    order: tuple[tuple[str, ObjectStatus], ...] = (
        ("deliveredTo", "delivered"), ("onTrayOf", "on_tray"), ("heldBy", "grasped"), ("aboveOf", "on_workspace"))
    for key, status in order:
        if key in props:
            return status
    return "unknown"


def _object(node: NamedNode, props: dict[str, list[Term]]) -> ObjectInfo:
    return ObjectInfo(
        name=local_name(node), cls=local_name(props["directType"][0]), status=_status(props),
        parent=local_name(props["aboveOf"][0]) if "aboveOf" in props else "",
        location=Point3D(_one(props, "xCoord"), _one(props, "yCoord"), _one(props, "zCoord")),
        l=_one(props, "lengthOfObject"), w=_one(props, "widthOfObject"), h=_one(props, "heightOfObject"),
        yaw=_one(props, "yawDegrees"), detected=text(props["detected"][0]) == "true",
        not_found_on=sorted(local_name(t) for t in props.get("notFoundOn", [])),
    )


def objects(store: Store) -> list[ObjectInfo]:
    """Every graspable object, sorted by name."""
    return sorted((_object(n, _properties(store, n)) for n in _nodes_of(store, "GraspableObject")), key=lambda i: i.name)


def object_info(store: Store, name: str) -> ObjectInfo:
    """What the KB believes about object `name`; not_found names the known objects."""
    if kind_of(store, name) != "GraspableObject":
        known = ", ".join(i.name for i in objects(store))
        raise UnknownName(f"no graspable object {name!r} in map {map_name(store)}; known: {known}")
    node = individual(name)
    return _object(node, _properties(store, node))


def _furniture(node: NamedNode, props: dict[str, list[Term]]) -> Furniture:
    return Furniture(local_name(node), local_name(props["directType"][0]), _one(props, "xCoord"), _one(props, "yCoord"),
                     _one(props, "yawDegrees"), _one(props, "lengthOfObject"), _one(props, "widthOfObject"),
                     _one(props, "heightOfObject"))


def furniture(store: Store, name: str | None = None) -> list[Furniture]:
    """Every furniture piece sorted by name, or only `name` (not_found names the known pieces)."""
    if name is None:
        return sorted((_furniture(n, _properties(store, n)) for n in _nodes_of(store, "FurniturePiece")), key=lambda f: f.name)
    if kind_of(store, name) != "FurniturePiece":
        known = ", ".join(f.name for f in furniture(store))
        raise UnknownName(f"no furniture {name!r} in map {map_name(store)}; known: {known}")
    node = individual(name)
    return [_furniture(node, _properties(store, node))]


def walls(store: Store) -> list[Wall]:
    """The map's wall segments in map order."""
    return [Wall((_num(r, "ax"), _num(r, "ay")), (_num(r, "bx"), _num(r, "by"))) for r in _select(store, _WALLS)]


def cylinders(store: Store) -> list[Cylinder]:
    """The map's round obstacles in map order."""
    return [Cylinder(_num(r, "x"), _num(r, "y"), _num(r, "r")) for r in _select(store, _CYLINDERS)]


def places(store: Store) -> list[Place]:
    """The named places, sorted by name."""
    props = [(n, _properties(store, n)) for n in _nodes_of(store, "NamedPlace")]
    return sorted((Place(local_name(n), _one(p, "xCoord"), _one(p, "yCoord"), _one(p, "yawDegrees")) for n, p in props),
                  key=lambda p: p.name)


def robot_at(store: Store) -> str:
    """The place or furniture piece the robot is near."""
    for q in store.quads_for_pattern(individual(ROBOT_NAME), srs("robotAt"), None):
        return local_name(q.object)
    raise NoMap(_NO_MAP)


_decode_outline = msgspec.json.Decoder(list[Outline]).decode


def robots(store: Store) -> list[RobotState]:
    """Every robot: the home's own first, then by name; where it is, what it holds (by the objects' relations), the
    region it reserved and where it last stood."""
    map_name(store)
    out = []
    for node in sorted(_nodes_of(store, "Robot"), key=lambda n: (local_name(n) != ROBOT_NAME, local_name(n))):
        at = next((local_name(q.object) for q in store.quads_for_pattern(node, srs("robotAt"), None)), "")
        holding = sorted(local_name(q.subject) for q in store.quads_for_pattern(None, srs("heldBy"), node))
        tray = sorted(local_name(q.subject) for q in store.quads_for_pattern(None, srs("onTrayOf"), node))
        region = next((_decode_outline(text(q.object)) for q in store.quads_for_pattern(node, srs("reservedRegion"), None)), [])
        margin = next((float(text(q.object)) for q in store.quads_for_pattern(node, srs("reservedMargin"), None)), 0.0)
        xy = [next((float(text(q.object)) for q in store.quads_for_pattern(node, srs(p), None)), None) for p in ("xCoord", "yCoord")]
        stands = Point2(xy[0], xy[1]) if xy[0] is not None and xy[1] is not None else None
        out.append(RobotState(local_name(node), at, holding, tray, region, margin, stands))
    return out


def workspaces(store: Store, info: ObjectInfo, excluded: frozenset[str] = frozenset()) -> list[Workspace]:
    """Where `info`'s object may be: the believed workspace first, then by class likelihood (ties by name),
    leaving out the workspaces it was not found on and `excluded`."""
    likelihood = {_name(r, "ws"): _num(r, "likelihood") for r in _select(store, _LIKELIHOODS, o=individual(info.name))}
    skip = excluded | set(info.not_found_on)
    pieces = [f for f in furniture(store) if f.name not in skip and (f.name in likelihood or f.name == info.parent)]
    pieces.sort(key=lambda f: (f.name != info.parent, -likelihood.get(f.name, 0.0), f.name))
    return [Workspace(f, likelihood.get(f.name, 0.0), f.name == info.parent) for f in pieces]
