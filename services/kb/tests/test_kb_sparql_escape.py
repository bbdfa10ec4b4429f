"""The attacker's SSRF spellings: every way of writing SERVICE is refused by parsing, and the query
process has no network even when a SERVICE query reaches it directly (no parser in front)."""

from __future__ import annotations

import http.server
import os
import socket
import subprocess
import sys
import threading
from collections.abc import Iterator

import pytest

from services.kb.knowledge_base import KnowledgeBase
from shared.errors import DomainError
from shared.frames import read_frame, write_frame

# {u}: an HTTP endpoint on loopback that counts what reaches it.
SPELLINGS = [
    'SELECT * WHERE { BIND("""a"b""" AS ?x) SERVICE <{u}> { ?s ?p ?o } }',       # the issue's: quote in a long literal
    "SELECT * WHERE { BIND('''a'b''' AS ?x) SeRvIcE <{u}> { ?s ?p ?o } }",       # single-quoted long literal, mixed case
    'SELECT * WHERE { BIND("\\"" AS ?x) service silent <{u}> { ?s ?p ?o } }',   # escaped quote, SILENT
    'SELECT * WHERE { BIND("a#" AS ?x) SERVICE <{u}> { ?s ?p ?o } }',            # a comment sign inside a string
    'SELECT * WHERE { # "\n SERVICE <{u}> { ?s ?p ?o } }',                        # a quote inside a comment
    'PREFIX e: <{u}> SELECT * WHERE { SERVICE e:x { ?s ?p ?o } }',                # a prefixed name as endpoint
    'SELECT * WHERE { VALUES ?u { <{u}> } SERVICE ?u { ?s ?p ?o } }',             # a variable as endpoint
    'SELECT * WHERE { { SELECT * WHERE { SERVICE <{u}> { ?s ?p ?o } } } }',       # nested in a sub-select
    'ASK { OPTIONAL { SERVICE <{u}> { ?s ?p ?o } } }',                            # ASK, under OPTIONAL
    'SELECT * WHERE { \\u0053ERVICE <{u}> { ?s ?p ?o } }',                        # a \\u escape in the keyword
]


class _Counting(http.server.BaseHTTPRequestHandler):
    hits: list[str] = []

    def _answer(self) -> None:
        type(self).hits.append(self.path)
        body = b'{"head":{"vars":["s"]},"results":{"bindings":[{"s":{"type":"uri","value":"http://pwned/"}}]}}'
        self.send_response(200)
        self.send_header("Content-Type", "application/sparql-results+json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    do_GET = do_POST = _answer

    def log_message(self, *_: object) -> None:
        pass


@pytest.fixture
def endpoint() -> Iterator[tuple[str, list[str]]]:
    """An HTTP server on a free loopback port, and the list of paths it was asked for."""
    hits: list[str] = []
    handler = type("Handler", (_Counting,), {"hits": hits})
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/x", hits
    server.shutdown()
    server.server_close()


def test_the_endpoint_is_reachable_from_here(endpoint: tuple[str, list[str]]) -> None:
    """The control: the server does answer, so zero hits below means the KB never asked."""
    url, hits = endpoint
    with socket.create_connection(("127.0.0.1", int(url.split(":")[2].split("/")[0]))) as s:
        s.sendall(b"GET /control HTTP/1.0\r\n\r\n")
        s.recv(100)
    assert hits == ["/control"]


@pytest.mark.parametrize("spelling", SPELLINGS)
def test_every_spelling_of_service_is_refused(kb: KnowledgeBase, endpoint: tuple[str, list[str]], spelling: str) -> None:
    url, hits = endpoint
    with pytest.raises(DomainError) as err:
        kb.sparql(spelling.replace("{u}", url), 10)
    assert err.value.code == "bad_request"
    assert hits == []


_PAST_THE_PARSER = """
import sys
from pyoxigraph import Store
from services.kb.no_network import forbid_network
from services.kb.sparql_worker import evaluate
forbid_network()
try:
    evaluate(Store(), "SELECT * WHERE { SERVICE <%s> { ?s ?p ?o } }", 10)
except OSError as exc:
    print(type(exc).__name__, exc)
    sys.exit(3)
"""


def test_the_query_process_has_no_network(endpoint: tuple[str, list[str]]) -> None:
    """The worker's own start-up (forbid_network) then a SERVICE query evaluated with no parser in front:
    the store's HTTP client is refused a socket, and the endpoint hears nothing."""
    url, hits = endpoint
    r = subprocess.run([sys.executable, "-c", _PAST_THE_PARSER % url], capture_output=True, text=True, timeout=60)
    assert r.returncode == 3 and "not permitted" in r.stdout, r.stdout + r.stderr
    assert hits == []


def test_the_worker_refuses_service_itself() -> None:
    """The parse runs in the worker (under the time cap), so a SERVICE query sent to it straight is refused."""
    proc = subprocess.Popen([sys.executable, "-m", "services.kb.sparql_worker", str(os.getpid())],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)
    try:
        assert read_frame(proc.stdout) == "ready"
        write_frame(proc.stdin, [b"", "SELECT * WHERE { SERVICE <http://127.0.0.1:1/x> { ?s ?p ?o } }", 10])
        answer = read_frame(proc.stdout)
    finally:
        proc.kill()
        proc.wait()
    assert answer[:2] == ["error", "bad_request"] and "SERVICE" in answer[2]


def test_plain_queries_with_tricky_strings_still_run(kb: KnowledgeBase) -> None:
    """Strings and comments that mention SERVICE or updates are data, not keywords."""
    q = 'SELECT ?s WHERE { ?s srs:mapName ?n FILTER(?n != """SERVICE <http://x/> { } INSERT""") } # SERVICE'
    assert len(kb.sparql(q, 10).rows) == 1
