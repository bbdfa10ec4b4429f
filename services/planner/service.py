"""The planner service on the backbone: `plan` (the fetch task, from the KB's facts or a given state)
and `solve` (PDDL text), mapping the core's failures to typed RPC errors."""

from __future__ import annotations

import msgspec

from services.planner.fetch import TASKS, BadFacts, UnknownObject, fetch_domain, mental_actions, plan_fetch, symbol
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import solve
from services.planner.search import Limits, NoPlan
from services.planner.sexpr import PddlError
from shared.messages.kb import FactsReply, FactsRequest
from shared.messages.planner import FetchStep, PlanReply, PlanRequest, SolveReply, SolveRequest, Step
from shared.rpc import RpcError
from shared.service import ServiceContext


class PlannerOptions(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """What `--option` may set on the planner: the most any request may ask for (a request's own limits are capped
    by these, so no caller can hold the planner for hours or take the machine's memory)."""

    max_time_s: float = 30.0
    max_memory_mb: float = 2048.0


def capped(time_limit_s: float, memory_limit_mb: float, caps: PlannerOptions) -> Limits:
    """A request's limits, each at most the service's cap; bad_request for one that is not positive."""
    if not (time_limit_s > 0 and memory_limit_mb > 0):
        raise RpcError("bad_request", f"limits must be positive (time_limit_s={time_limit_s:g}, "
                                      f"memory_limit_mb={memory_limit_mb:g})")
    return Limits(min(time_limit_s, caps.max_time_s), min(memory_limit_mb, caps.max_memory_mb))


def plan_task(ctx: ServiceContext, req: PlanRequest, caps: PlannerOptions) -> PlanReply:
    """Plan the task for the object from the given state, or from the KB's facts when none is given."""
    if req.task not in TASKS:
        raise RpcError("bad_request", f"unknown task {req.task!r}; known tasks: {', '.join(TASKS)}")
    state = req.state or ctx.client.call("kb", "facts", FactsRequest(obj=req.obj), FactsReply)
    try:
        found = plan_fetch(req.obj, state.objects, state.atom_lists(), req.search,
                           capped(req.time_limit_s, req.memory_limit_mb, caps))
    except UnknownObject as exc:
        raise RpcError("not_found", str(exc)) from exc
    except BadFacts as exc:
        raise RpcError("bad_request", str(exc)) from exc
    except NoPlan as exc:
        raise RpcError("no_solution", f"no plan to fetch {req.obj}: {exc}") from exc
    steps = [FetchStep(name, list(args), symbol(name, args), mental_actions(name, args)) for name, args in found.plan.steps]
    return PlanReply(req.task, req.obj, steps, found.workspace, req.search, found.plan.expanded)


def solve_text(req: SolveRequest, caps: PlannerOptions) -> SolveReply:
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
        plan = solve(problem, req.search, capped(req.time_limit_s, req.memory_limit_mb, caps))
    except NoPlan as exc:
        raise RpcError("no_solution", str(exc)) from exc
    except PddlError as exc:
        raise RpcError("bad_request", f"problem: {exc}") from exc
    return SolveReply([Step(n, list(a)) for n, a in plan.steps], req.search, plan.expanded, plan.evaluated, plan.cost)


def build(ctx: ServiceContext) -> None:
    """Parse the fetch domain up front, then serve `plan` and `solve`."""
    caps = ctx.typed_options(PlannerOptions)
    fetch_domain()
    ctx.server.add("plan", PlanRequest, PlanReply, lambda req: plan_task(ctx, req, caps), idempotent=True)
    ctx.server.add("solve", SolveRequest, SolveReply, lambda req: solve_text(req, caps), idempotent=True)
