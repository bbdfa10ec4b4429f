"""The planner service on the backbone: `plan` (the fetch task, from the KB's facts or a given state)
and `solve` (PDDL text), mapping the core's failures to typed RPC errors."""

from __future__ import annotations

from services.planner.fetch import TASKS, BadFacts, UnknownObject, fetch_domain, mental_actions, plan_fetch, symbol
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import solve
from services.planner.search import Limits, NoPlan
from services.planner.sexpr import PddlError
from shared.messages.kb import FactsReply, FactsRequest
from shared.messages.planner import FetchStep, PlanReply, PlanRequest, SolveReply, SolveRequest, Step
from shared.rpc import RpcError
from shared.service import ServiceContext


def plan_task(ctx: ServiceContext, req: PlanRequest) -> PlanReply:
    """Plan the task for the object from the given state, or from the KB's facts when none is given."""
    if req.task not in TASKS:
        raise RpcError("bad_request", f"unknown task {req.task!r}; known tasks: {', '.join(TASKS)}")
    state = req.state or ctx.client.call("kb", "facts", FactsRequest(obj=req.obj), FactsReply)
    try:
        found = plan_fetch(req.obj, state.objects, state.atom_lists(), req.search, Limits(req.time_limit_s, req.memory_limit_mb))
    except UnknownObject as exc:
        raise RpcError("not_found", str(exc)) from exc
    except BadFacts as exc:
        raise RpcError("bad_request", str(exc)) from exc
    except NoPlan as exc:
        raise RpcError("no_solution", f"no plan to fetch {req.obj}: {exc}") from exc
    steps = [FetchStep(name, list(args), symbol(name, args), mental_actions(name, args)) for name, args in found.plan.steps]
    return PlanReply(req.task, req.obj, steps, found.workspace, req.search, found.plan.expanded)


def solve_text(req: SolveRequest) -> SolveReply:
    """Solve a PDDL domain and problem given as text."""
    try:
        domain = parse_domain(req.domain)
    except PddlError as exc:
        raise RpcError("bad_request", f"domain: {exc}") from exc
    try:
        problem = parse_problem(req.problem, domain)
    except PddlError as exc:
        raise RpcError("bad_request", f"problem: {exc}") from exc
    try:
        plan = solve(problem, req.search, Limits(req.time_limit_s, req.memory_limit_mb))
    except NoPlan as exc:
        raise RpcError("no_solution", str(exc)) from exc
    except PddlError as exc:
        raise RpcError("bad_request", f"problem: {exc}") from exc
    return SolveReply([Step(n, list(a)) for n, a in plan.steps], req.search, plan.expanded, plan.evaluated, plan.cost)


def build(ctx: ServiceContext) -> None:
    """Parse the fetch domain up front, then serve `plan` and `solve`."""
    fetch_domain()
    ctx.server.add("plan", PlanRequest, PlanReply, lambda req: plan_task(ctx, req), idempotent=True)
    ctx.server.add("solve", SolveRequest, SolveReply, solve_text, idempotent=True)
