"""The planner service over real Zenoh on loopback, with the real KB service as its source of facts."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from services.planner.service import build as build_planner
from shared.messages.kb import Atom, FactsReply, FactsRequest, NotFound, UpdateReply, UpdateRequest
from shared.messages.planner import PlanReply, PlanRequest, SolveReply, SolveRequest
from shared.rpc import Client, RemoteError
from shared.testing import registered_build, rpc_client, running_router, running_service

BLOCKS = """(define (domain b) (:predicates (on ?x ?y) (clear ?x) (table ?x))
 (:action lift :parameters (?x ?y) :precondition (and (on ?x ?y) (clear ?x)) :effect (and (table ?x) (clear ?y) (not (on ?x ?y)))))"""


@pytest.fixture(scope="module")
def client() -> Iterator[Client]:
    """A client on a router with the KB (IPA kitchen) and the planner running."""
    with running_router() as endpoint, running_service("kb", registered_build("kb"), endpoint), running_service("planner", build_planner, endpoint), rpc_client(endpoint) as c:
        yield c


def test_plan_from_the_kb_then_replan_after_a_miss(client: Client) -> None:
    facts = client.call("kb", "facts", FactsRequest(obj="MilkBox0"), FactsReply)
    first = [a[2] for a in facts.atom_lists() if a[0] == "candidate"][0]
    reply = client.call("planner", "plan", PlanRequest("fetch", "MilkBox0"), PlanReply)
    assert reply.workspace == first
    assert reply.steps[0].symbol == "move(base, near, workspace_of(MilkBox0))"
    assert reply.steps[0].mental == ["ground(near, base_poses(search(workspace_of(MilkBox0))))"]
    assert reply.steps[2].mental == ["ground(near, base_region(grasp(MilkBox0)))"]
    assert [s.name for s in reply.steps][-1] == "deliver" and len(reply.steps) == 7

    client.call("kb", "update", UpdateRequest(NotFound("MilkBox0", first)), UpdateReply)
    again = client.call("planner", "plan", PlanRequest("fetch", "MilkBox0", search="gbfs"), PlanReply)
    assert again.workspace != first
    after = client.call("kb", "facts", FactsRequest(obj="MilkBox0"), FactsReply)
    at, xy = next(a[1] for a in after.atom_lists() if a[0] == "robot-at"), after.position_table()
    left = [a[2] for a in after.atom_lists() if a[0] == "candidate"]
    assert again.workspace == min(left, key=lambda w: math.dist(xy[at], xy[w]) + math.dist(xy[w], xy["order"]))  # the nearest, not the next likely


def test_plan_from_an_explicit_state(client: Client) -> None:
    state = FactsReply({"item": ["Medicine0"], "workspace": ["IkeaShelfMilan"], "place": ["home", "order"]},
                       [Atom(a) for a in (["robot-at", "home"], ["gripper-empty"], ["user-at", "order"], ["candidate", "Medicine0", "IkeaShelfMilan"])])
    reply = client.call("planner", "plan", PlanRequest("fetch", "Medicine0", state=state), PlanReply)
    assert reply.workspace == "IkeaShelfMilan"
    assert reply.steps[2].symbol == "move(base, near, Medicine0)"


@pytest.mark.parametrize(
    ("request_", "code", "text"),
    [
        (PlanRequest("dance", "MilkBox0"), "bad_request", "unknown task 'dance'"),
        (PlanRequest("fetch", "Spoon0", state=FactsReply({"item": ["MilkBox0"]}, [])), "not_found", "unknown object 'Spoon0'"),
        (PlanRequest("fetch", "MilkBox0", state=FactsReply({"item": ["MilkBox0"], "place": ["home"]}, [Atom(["robot-at", "home"])])), "no_solution", "no candidate workspace is left"),
        (PlanRequest("fetch", "MilkBox0", state=FactsReply({"item": ["MilkBox0"]}, [Atom(["fly", "MilkBox0"])])), "bad_request", "unknown predicate"),
    ],
)
def test_bad_plan_requests_get_typed_errors(client: Client, request_: PlanRequest, code: str, text: str) -> None:
    with pytest.raises(RemoteError) as err:
        client.call("planner", "plan", request_, PlanReply)
    assert err.value.code == code and text in err.value.message


def test_solve_pddl_text(client: Client) -> None:
    problem = "(define (problem p) (:domain b) (:objects a b c) (:init (on a b) (on b c) (clear a) (table c)) (:goal (table b)))"
    reply = client.call("planner", "solve", SolveRequest(BLOCKS, problem), SolveReply)
    assert [(s.name, s.args) for s in reply.steps] == [("lift", ["a", "b"]), ("lift", ["b", "c"])]
    with pytest.raises(RemoteError) as err:
        client.call("planner", "solve", SolveRequest(BLOCKS, problem.replace("(table b)", "(> (height b) 1)")), SolveReply)
    assert err.value.code == "bad_request" and "problem: line 1: numeric fluents ('>') is outside" in err.value.message
    with pytest.raises(RemoteError) as err:
        client.call("planner", "solve", SolveRequest(BLOCKS, problem.replace("(on b c)", "")), SolveReply)
    assert err.value.code == "no_solution" and "goal unreachable" in err.value.message
