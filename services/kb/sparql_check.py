"""Whether a SPARQL text is a read-only SELECT or ASK that reaches no other endpoint, decided by parsing.

The query is parsed and translated to SPARQL algebra with rdflib (a second, independent SPARQL 1.1
parser), then the algebra is walked: only SelectQuery and AskQuery pass, and any ServiceGraphPattern
(SERVICE, however spelt: case, comments, prefixed names, quotes inside literals) is refused. What rdflib
cannot parse is refused too, so a query must be plain SPARQL 1.1 to both parsers. The worker that
evaluates it has no network either (services/kb/no_network.py), so a parser disagreement is no way out.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from pyparsing import ParseException
from rdflib.plugins.sparql.algebra import translateQuery
from rdflib.plugins.sparql.parser import parseQuery, parseUpdate
from rdflib.plugins.sparql.parserutils import CompValue

from shared.rpc.errors import RpcError
from shared.text import quote

_FORMS = {"SelectQuery": "SELECT", "AskQuery": "ASK"}


def _nodes(node: Any) -> Iterator[CompValue]:
    """Every algebra node under `node` (lists, dicts and CompValues alike), `node` included."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, CompValue):
            yield n
            stack.extend(n.values())
        elif isinstance(n, Mapping):
            stack.extend(n.values())
        elif isinstance(n, (list, tuple)):
            stack.extend(n)


def _is_update(query: str) -> bool:
    try:
        parseUpdate(query)
    except Exception:  # pyparsing and rdflib raise many types for text that is not an update
        return False
    return True


def check_query(query: str, prefixes: Mapping[str, str]) -> str:
    """The form ("SELECT" or "ASK") of `query`; RpcError bad_request for updates, other forms, SERVICE or bad syntax."""
    try:
        algebra = translateQuery(parseQuery(query), initNs=dict(prefixes)).algebra
    except ParseException as exc:
        if _is_update(query):
            raise RpcError("bad_request", "the sparql method is read-only: updates are refused (SELECT and ASK only)") from None
        raise RpcError("bad_request", f"not a SPARQL 1.1 query: {quote(str(exc))}") from None
    except Exception as exc:  # rdflib's translation raises plain Exceptions (e.g. an unknown prefix)
        raise RpcError("bad_request", f"not a SPARQL 1.1 query: {quote(str(exc))}") from None
    form = _FORMS.get(algebra.name)
    if form is None:
        raise RpcError("bad_request", f"the sparql method is read-only: {algebra.name} is refused (SELECT and ASK only)")
    if any(n.name == "ServiceGraphPattern" for n in _nodes(algebra)):
        raise RpcError("bad_request", "the sparql method is read-only: SERVICE (a call to another endpoint) is refused")
    return form
