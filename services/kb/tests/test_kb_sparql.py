"""The sparql method: read-only SELECT/ASK, parser messages, row and time caps, and it keeps serving."""

from __future__ import annotations

import os
import signal
import threading
import time

import msgspec
import pytest

from services.kb.knowledge_base import KnowledgeBase
from shared.errors import DomainError
from shared.messages.kb import Detected, Reset, Row

_RUNAWAY = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i . ?j ?k ?l }"


def _refused(kb: KnowledgeBase, query: str) -> DomainError:
    with pytest.raises(DomainError) as err:
        kb.sparql(query, 10)
    return err.value


def test_select_and_ask_see_the_current_state(kb: KnowledgeBase) -> None:
    reply = kb.sparql("SELECT ?ws WHERE { map:MilkBox0 srs:aboveOf ?ws }", 10)
    assert (reply.form, reply.variables, reply.rows, reply.truncated) == (
        "select", ["ws"], [Row(["<http://www.srs-project.eu/ontologies/map#Table0>"])], False)
    kb.update(Detected("MilkBox0", "Dishwasher0", -2.95, 0.2, 0.95))
    assert kb.sparql("ASK { map:MilkBox0 srs:aboveOf map:Dishwasher0 ; srs:detected true }", 10).boolean is True
    assert kb.sparql("ASK { map:MilkBox0 srs:aboveOf map:Table0 }", 10).boolean is False


def test_subproperties_are_in_the_ontology(kb: KnowledgeBase) -> None:
    rows = kb.sparql("SELECT ?p WHERE { ?p rdfs:subPropertyOf srs:spatiallyRelated } ORDER BY ?p", 10).rows
    assert [r.terms[0].rsplit("#", 1)[1].rstrip(">") for r in rows] == ["aboveOf", "deliveredTo", "insideOf", "robotAt"]


@pytest.mark.parametrize("update", [
    "INSERT DATA { map:X a srs:Table }",
    "PREFIX ex: <http://example.com/#select> DELETE WHERE { ?s ?p ?o }",
    "# a comment\nCLEAR ALL",
    "DROP DEFAULT",
    "LOAD <http://example.com/data.ttl>",
    "SELECT * WHERE { SERVICE <http://example.com/sparql> { ?s ?p ?o } }",
])
def test_updates_and_federation_are_refused(kb: KnowledgeBase, update: str) -> None:
    before = kb.sparql("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }", 1).rows
    err = _refused(kb, update)
    assert err.code == "bad_request" and "read-only" in err.message
    assert kb.sparql("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }", 1).rows == before
    assert kb.location_of("MilkBox0").parent == "Table0"


def test_keywords_inside_iris_and_strings_are_not_refused(kb: KnowledgeBase) -> None:
    reply = kb.sparql('SELECT ?s WHERE { ?s srs:mapName ?n FILTER(?n != "insert delete") } # drop', 10)
    assert len(reply.rows) == 1


def test_malformed_queries_get_the_parser_message(kb: KnowledgeBase) -> None:
    err = _refused(kb, "SELECT ?x WHERE { ?x srs:aboveOf }")
    assert err.code == "bad_request" and "line:1" in err.message


def test_construct_is_refused(kb: KnowledgeBase) -> None:
    assert _refused(kb, "CONSTRUCT WHERE { ?s ?p ?o }").code == "bad_request"


def test_rows_are_capped(kb: KnowledgeBase) -> None:
    assert len(kb.sparql("SELECT * WHERE { ?s ?p ?o }", 7).rows) == 7
    capped = kb.sparql("SELECT * WHERE { ?s ?p ?o }", 10_000)
    assert (len(capped.rows), capped.truncated) == (50, True)


def test_a_runaway_query_times_out_and_the_kb_keeps_serving(kb: KnowledgeBase) -> None:
    assert _refused(kb, _RUNAWAY).code == "timeout"
    assert kb.sparql("ASK { map:Table0 a srs:Table }", 1).boolean is True
    assert kb.location_of("MilkBox0").parent == "Table0"


def _stopped_for(kb: KnowledgeBase, seconds: float | None) -> threading.Thread:
    """A thread that stops the query process as soon as it is given a query (SIGSTOP: no CPU at all, as on a machine
    too busy to give a lowered process any) and, after `seconds` (None: never), lets it go on."""
    def starve() -> None:
        while kb._sandbox.stats.pid == 0:
            time.sleep(0.001)
        os.kill(pid := kb._sandbox.stats.pid, signal.SIGSTOP)
        if seconds is not None:
            time.sleep(seconds)
            os.kill(pid, signal.SIGCONT)
    return threading.Thread(target=starve, daemon=True)


def test_a_query_starved_of_cpu_for_longer_than_its_cap_is_still_answered(kb: KnowledgeBase) -> None:
    starve = _stopped_for(kb, 2.0)  # twice the 1 s cap, with no CPU spent meanwhile
    starve.start()
    began = time.monotonic()
    assert kb.sparql("ASK { map:Table0 a srs:Table }", 1).boolean is True
    assert time.monotonic() - began >= 2.0
    starve.join()


def test_a_query_that_gets_no_cpu_at_all_is_given_up(kb: KnowledgeBase) -> None:
    starve = _stopped_for(kb, None)
    starve.start()
    err = _refused(kb, "ASK { map:Table0 a srs:Table }")
    assert err.code == "timeout" and "too little CPU" in err.message
    assert kb.sparql("ASK { map:Table0 a srs:Table }", 1).boolean is True  # on the spare; the stopped one was killed


def test_a_result_far_over_a_pipe_buffer_arrives_whole(tmp_path) -> None:
    big = KnowledgeBase(tmp_path / "big", sparql_timeout_s=10.0, sparql_row_cap=100_000)
    try:
        big.reset(Reset("ipa-kitchen"))
        n = int(big.sparql("SELECT (COUNT(*) AS ?n) WHERE { ?s ?p ?o }", 1).rows[0].terms[0].split('"')[1])
        every = big.sparql("SELECT * WHERE { ?s ?p ?o . VALUES ?k { 1 2 3 4 5 6 } }", 100_000)
        assert len(every.rows) == 6 * n and not every.truncated
        assert len(msgspec.json.encode(every)) > 4 * 65536
    finally:
        big.close()
