"""Turns the ontology file and a shipped map (shared/environments) into the RDF triples the KB stores."""

from __future__ import annotations

from functools import cache
from importlib import resources

from pyoxigraph import Literal, NamedNode, RdfFormat, Triple, parse

from services.kb.vocabulary import KB_NAME, RDF_TYPE, ROBOT_NAME, SRS, individual, srs, text
from shared.environment import Environment, GraspableObject

SUBCLASS_OF = NamedNode("http://www.w3.org/2000/01/rdf-schema#subClassOf")
FURNITURE_ROOT = "FurniturePiece"
OBJECT_ROOT = "GraspableObject"


@cache
def ontology_triples() -> tuple[Triple, ...]:
    """The parsed ontology.ttl shipped beside this module."""
    data = (resources.files("services.kb") / "ontology.ttl").read_bytes()
    return tuple(Triple(q.subject, q.predicate, q.object) for q in parse(data, RdfFormat.TURTLE))


@cache
def _parents() -> dict[str, frozenset[str]]:
    parents: dict[str, set[str]] = {}
    for t in ontology_triples():
        if t.predicate == SUBCLASS_OF and text(t.subject).startswith(SRS):
            parents.setdefault(text(t.subject)[len(SRS):], set()).add(text(t.object)[len(SRS):])
    return {c: frozenset(p) for c, p in parents.items()}


@cache
def superclasses(cls: str) -> frozenset[str]:
    """`cls` and every ontology class above it (what an RDFS reasoner would infer as its types)."""
    return frozenset({cls}).union(*(superclasses(p) for p in _parents().get(cls, ())))


def classes_under(root: str) -> frozenset[str]:
    """Local names of the ontology classes that are `root` or (transitively) below it."""
    return frozenset(c for c in _parents() if root in superclasses(c))


def typed(node: NamedNode, cls: str) -> list[Triple]:
    """`node`'s direct type plus its inferred rdf:types, materialised so queries need no property paths."""
    return [Triple(node, srs("directType"), srs(cls))] + [Triple(node, RDF_TYPE, srs(c)) for c in sorted(superclasses(cls))]


def _number(value: float) -> Literal:
    return Literal(float(value))


def object_triples(env: Environment, obj: GraspableObject) -> list[Triple]:
    """A graspable object standing on its parent, at its estimated location (not yet detected)."""
    if obj.cls not in classes_under(OBJECT_ROOT):
        raise ValueError(f"object {obj.name}: class {obj.cls!r} is not a graspable-object class of the ontology")
    node = individual(obj.name)
    return [
        *typed(node, obj.cls),
        Triple(node, srs("aboveOf"), individual(env.piece(obj.parent).name)),
        Triple(node, srs("xCoord"), _number(obj.x)),
        Triple(node, srs("yCoord"), _number(obj.y)),
        Triple(node, srs("zCoord"), _number(round(env.altitude(obj), 9))),
        Triple(node, srs("yawDegrees"), _number(obj.yaw)),
        Triple(node, srs("lengthOfObject"), _number(obj.l)),
        Triple(node, srs("widthOfObject"), _number(obj.w)),
        Triple(node, srs("heightOfObject"), _number(obj.h)),
        Triple(node, srs("detected"), Literal(False)),
    ]


def reserved_names(env: Environment) -> set[str]:
    """Individual names the KB itself uses in `env`: the map, the robot, walls and cylinders."""
    return ({env.name, ROBOT_NAME} | {f"Wall{i}" for i in range(len(env.walls))}
            | {f"Cylinder{i}" for i in range(len(env.cylinders))})


def map_triples(env: Environment, objects: list[GraspableObject]) -> list[Triple]:
    """The semantic map of `env` with `objects` as the believed objects and the robot at home."""
    names = [f.name for f in env.furniture] + [p.name for p in env.places] + [o.name for o in objects]
    clashes = sorted({n for n in names if names.count(n) > 1} | {n for n in names if n in reserved_names(env)})
    if clashes:
        raise ValueError(f"names used twice or reserved in {env.name}: {', '.join(clashes)}")
    triples = [
        Triple(individual(env.name), RDF_TYPE, srs("SemanticMap")),
        Triple(srs(KB_NAME), srs("mapName"), Literal(env.name)),
        Triple(individual(ROBOT_NAME), RDF_TYPE, srs("Robot")),
        Triple(individual(ROBOT_NAME), srs("robotAt"), individual(env.place("home").name)),
    ]
    for f in env.furniture:
        if f.cls not in classes_under(FURNITURE_ROOT):
            raise ValueError(f"furniture {f.name}: class {f.cls!r} is not a furniture class of the ontology")
        node = individual(f.name)
        triples += typed(node, f.cls) + [
            Triple(node, srs(p), _number(v))
            for p, v in (("xCoord", f.x), ("yCoord", f.y), ("yawDegrees", f.yaw),
                         ("lengthOfObject", f.l), ("widthOfObject", f.w), ("heightOfObject", f.h))
        ]
    for p in env.places:
        node = individual(p.name)
        triples += [Triple(node, RDF_TYPE, srs("NamedPlace")), Triple(node, srs("xCoord"), _number(p.x)),
                    Triple(node, srs("yCoord"), _number(p.y)), Triple(node, srs("yawDegrees"), _number(p.yaw))]
    for i, w in enumerate(env.walls):
        node = individual(f"Wall{i}")
        triples += [Triple(node, RDF_TYPE, srs("Wall")), Triple(node, srs("index"), Literal(i))] + [
            Triple(node, srs(p), _number(v))
            for p, v in (("startX", w.a[0]), ("startY", w.a[1]), ("endX", w.b[0]), ("endY", w.b[1]))
        ]
    for i, c in enumerate(env.cylinders):
        node = individual(f"Cylinder{i}")
        triples += [Triple(node, RDF_TYPE, srs("CylindricalObstacle")), Triple(node, srs("index"), Literal(i)),
                    Triple(node, srs("xCoord"), _number(c.x)), Triple(node, srs("yCoord"), _number(c.y)),
                    Triple(node, srs("radius"), _number(c.r))]
    for o in objects:
        triples += object_triples(env, o)
    return triples
