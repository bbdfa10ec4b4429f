"""IRIs of the KB: the SRS ontology namespace, the namespace of map individuals, and term builders."""

from __future__ import annotations

import re

from pyoxigraph import BlankNode, Literal, NamedNode, Triple

SRS = "http://www.srs-project.eu/ontologies/srs.owl#"
MAP = "http://www.srs-project.eu/ontologies/map#"
RDF_TYPE = NamedNode("http://www.w3.org/1999/02/22-rdf-syntax-ns#type")
PREFIXES = {
    "srs": SRS,
    "map": MAP,
    "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#",
    "rdfs": "http://www.w3.org/2000/01/rdf-schema#",
    "owl": "http://www.w3.org/2002/07/owl#",
    "xsd": "http://www.w3.org/2001/XMLSchema#",
}
ROBOT_NAME = "COB3"
KB_NAME = "KnowledgeBase"
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*")


def srs(local: str) -> NamedNode:
    """An ontology term, e.g. srs('aboveOf')."""
    return NamedNode(SRS + local)


def individual(name: str) -> NamedNode:
    """The map individual called `name`; ValueError if the name cannot be an individual's."""
    if not _NAME.fullmatch(name):
        raise ValueError(f"{name!r} is not a valid individual name (letters, digits, _ and -)")
    return NamedNode(MAP + name)


AnyTerm = NamedNode | BlankNode | Literal | Triple
"""What a pyoxigraph quad may hold in any position."""


def text(term: AnyTerm | None) -> str:
    """The lexical value of a node or literal; the KB stores no quoted triples, so one is a TypeError."""
    if term is None or isinstance(term, Triple):
        raise TypeError(f"expected a node or a literal, got {term!r}")
    return term.value


def local_name(node: AnyTerm) -> str:
    """The name after the namespace: 'MilkBox0' for map:MilkBox0, 'Table' for srs:Table."""
    return text(node).rsplit("#", 1)[1]
