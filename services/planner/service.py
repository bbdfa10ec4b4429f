"""The planner service on the backbone: `plan` (the fetch task, from the KB's facts or a given state)
and `solve` (PDDL text). Each request is solved in a child process of its own (services.planner.worker), within
its limits in every phase; the service's threads only wait, so `_health` answers during a long solve."""

from __future__ import annotations

import msgspec

from services.planner.fetch import TASKS, fetch_domain
from services.planner.search import Limits
from services.planner.worker import SolverPool
from shared.errors import BadOptions
from shared.messages.kb import FactsReply, FactsRequest
from shared.messages.planner import PlanReply, PlanRequest, SolveReply, SolveRequest
from shared.rpc import MAX_REQUEST_BYTES, RpcError
from shared.service import ServiceContext

SOLVE_BACKLOG = 16  # requests waiting for a solver; more are refused `unavailable`


class PlannerOptions(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """What `--option` may set on the planner: the most any request may ask for (a request's own limits are capped
    by these, so no caller can hold the planner for hours or take the machine's memory), and how many solves run
    at once (each in its own process)."""

    max_time_s: float = 30.0
    max_memory_mb: float = 2048.0
    solvers: int = 2


def capped(time_limit_s: float, memory_limit_mb: float, caps: PlannerOptions) -> Limits:
    """A request's limits, each at most the service's cap; bad_request for one that is not positive."""
    if not (time_limit_s > 0 and memory_limit_mb > 0):
        raise RpcError("bad_request", f"limits must be positive (time_limit_s={time_limit_s:g}, "
                                      f"memory_limit_mb={memory_limit_mb:g})")
    return Limits(min(time_limit_s, caps.max_time_s), min(memory_limit_mb, caps.max_memory_mb))


def plan_task(ctx: ServiceContext, pool: SolverPool, req: PlanRequest, caps: PlannerOptions) -> PlanReply:
    """Plan the task for the object from the given state, or from the KB's facts when none is given."""
    if req.task not in TASKS:
        raise RpcError("bad_request", f"unknown task {req.task!r}; known tasks: {', '.join(TASKS)}")
    limits = capped(req.time_limit_s, req.memory_limit_mb, caps)
    state = req.state or ctx.client.call("kb", "facts", FactsRequest(obj=req.obj), FactsReply)
    return msgspec.convert(pool.run("plan", msgspec.structs.replace(req, state=state), limits), PlanReply)


def solve_text(pool: SolverPool, req: SolveRequest, caps: PlannerOptions) -> SolveReply:
    """Solve a PDDL domain and problem given as text."""
    return msgspec.convert(pool.run("solve", req, capped(req.time_limit_s, req.memory_limit_mb, caps)), SolveReply)


def build(ctx: ServiceContext) -> None:
    """Parse the fetch domain up front (a broken one fails the start), start the solvers, serve `plan` and `solve`
    in a lane of their own."""
    caps = ctx.typed_options(PlannerOptions)
    if caps.solvers < 1:
        raise BadOptions(f"planner: option solvers must be at least 1, got {caps.solvers}")
    fetch_domain()
    pool = SolverPool(spares=caps.solvers)
    ctx.on_close(pool.close)
    ctx.health_extra = pool.status
    ctx.server.add_lane("solve", workers=caps.solvers, backlog=SOLVE_BACKLOG)
    ctx.server.add("plan", PlanRequest, PlanReply, lambda req: plan_task(ctx, pool, req, caps), idempotent=True,
                   lane="solve", max_bytes=MAX_REQUEST_BYTES)
    ctx.server.add("solve", SolveRequest, SolveReply, lambda req: solve_text(pool, req, caps), idempotent=True,
                   lane="solve", max_bytes=MAX_REQUEST_BYTES)
