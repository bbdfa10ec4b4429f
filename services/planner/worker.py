"""Every solve in a child process, so a request's limits hold in every phase (parsing, grounding, compiling,
search) by construction: the child's address space is capped (RLIMIT_AS) at its size before the request plus the
request's `memory_limit_mb`, and the parent kills it at the request's `time_limit_s`. The planner's own process
only waits, so its `_health` answers meanwhile.

The parent keeps children started ahead (`python -m services.planner.worker PARENT_PID`: imports done, the fetch
domain parsed), so a request does not wait for an interpreter, and gives a child the next request while it stays
near its idle size (a child that was killed, hit its memory limit or grew is replaced). They talk in frames
(shared/frames.py): the child says ["ready", idle_mb], then answers each [kind, request, time_s, memory_mb] with
[status, reply or code, message, peak_mb, rss_mb], status "ok" or "error". A child whose parent dies leaves within
shared.orphans.POLL_S (it watches its parent's pid: the threads that start the spares end, so no PDEATHSIG), and its
CPU limit (RLIMIT_CPU, the time limit plus a margin) backs that.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import resource
import select
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from typing import Any

import msgspec

from services.planner.fetch import BadFacts, UnknownObject, fetch_domain, mental_actions, plan_fetch, symbol
from services.planner.parser import parse_domain, parse_problem
from services.planner.planner import solve
from services.planner.search import Limits, NoPlan
from services.planner.sexpr import PddlError
from shared.errors import DomainError
from shared.frames import read_frame, write_frame
from shared.messages.planner import FetchStep, PlanReply, PlanRequest, SolveReply, SolveRequest, Step
from shared.orphans import watch_parent
from shared.rpc import RpcError

START_S = 60.0  # how long a child may take to start on a loaded machine
CPU_MARGIN_S = 5  # an orphaned child's CPU allowance beyond its time limit
REUSE_GROWTH_MB = 64.0  # a child grown more than this over its idle size is replaced rather than given more work
_PAGE = os.sysconf("SC_PAGE_SIZE")


def solve_text(req: SolveRequest, limits: Limits) -> SolveReply:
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
        plan = solve(problem, req.search, limits)
    except NoPlan as exc:
        raise RpcError("no_solution", str(exc)) from exc
    except PddlError as exc:
        raise RpcError("bad_request", f"problem: {exc}") from exc
    return SolveReply([Step(n, list(a)) for n, a in plan.steps], req.search, plan.expanded, plan.evaluated, plan.cost)


def plan_state(req: PlanRequest, limits: Limits) -> PlanReply:
    """Plan the fetch of `req.obj` from `req.state` (the service fills it from the KB when the caller did not)."""
    assert req.state is not None
    try:
        found = plan_fetch(req.obj, req.state.objects, req.state.atom_lists(), req.search, limits, req.state.position_table())
    except UnknownObject as exc:
        raise RpcError("not_found", str(exc)) from exc
    except BadFacts as exc:
        raise RpcError("bad_request", str(exc)) from exc
    except NoPlan as exc:
        raise RpcError("no_solution", f"no plan to fetch {req.obj}: {exc}") from exc
    steps = [FetchStep(name, list(args), symbol(name, args), mental_actions(name, args)) for name, args in found.plan.steps]
    return PlanReply(req.task, req.obj, steps, found.workspace, req.search, found.plan.expanded)


def _answer(kind: str, request: Any, limits: Limits) -> msgspec.Struct:
    if kind == "solve":
        return solve_text(msgspec.convert(request, SolveRequest), limits)
    return plan_state(msgspec.convert(request, PlanRequest), limits)


def _memory_limit(limit_mb: float) -> str:
    return f"memory limit of {limit_mb:g} MB reached"


def _limit_self(limits: Limits) -> None:
    """Cap this process: address space at its present size plus the memory limit; CPU at what it used so far plus
    the time limit and a margin (only an orphan meets it: the parent kills at the time limit)."""
    resource.setrlimit(resource.RLIMIT_AS, (_size_bytes() + int(limits.memory_mb * 2**20), resource.RLIM_INFINITY))
    used = resource.getrusage(resource.RUSAGE_SELF)
    cpu = math.ceil(used.ru_utime + used.ru_stime + limits.time_s) + CPU_MARGIN_S
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, resource.RLIM_INFINITY))  # the soft limit's SIGXCPU ends it


def _size_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[0]) * _PAGE


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * _PAGE / 2**20


def _serve(kind: str, request: Any, limits: Limits) -> list[Any]:
    """One request within `limits`: [status, reply or code, message]."""
    out_of_memory = _memory_limit(limits.memory_mb)  # made before the cap: there may be no room for it after
    try:
        _limit_self(limits)
        try:
            return ["ok", _answer(kind, request, limits), ""]
        finally:  # before any handler below runs: room to tell what happened
            resource.setrlimit(resource.RLIMIT_AS, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
    except DomainError as exc:
        return ["error", exc.code, exc.message]
    except MemoryError:
        return ["error", "no_solution", out_of_memory]
    except Exception as exc:  # a bug: told as internal, one line
        return ["error", "internal", f"{type(exc).__name__}: {exc}"]


def main() -> None:
    """Child side: get ready, then answer requests until the parent closes the pipe."""
    watch_parent(int(sys.argv[1]))  # the parent died: nobody waits for the answer
    fetch_domain()
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    write_frame(stdout, ["ready", _rss_mb()])
    while True:
        try:
            kind, request, time_s, memory_mb = read_frame(stdin)
        except EOFError:
            return
        answer = _serve(kind, request, Limits(time_s, memory_mb))
        write_frame(stdout, [*answer, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, _rss_mb()])


@dataclass
class PoolStats:
    """What `_health` tells about the requests: how many run now, how many ended (answered or not), how many were
    stopped at their time limit, and the peak resident memory of the child that ran the last one."""

    solving: int = 0
    ended: int = 0
    stopped: int = 0
    last_peak_mb: float = 0.0


@dataclass
class _Child:
    """A started child process and its resident size when idle."""

    proc: subprocess.Popen[bytes]
    idle_mb: float


class SolverPool:
    """Runs each request in a child process, keeping `spares` children ready."""

    def __init__(self, spares: int = 1) -> None:
        self.spares = spares
        self.stats = PoolStats()
        self._ready: list[_Child] = []
        self._starting = 0
        self._closed = False
        self._lock = threading.Lock()
        self._refill()

    def status(self) -> dict[str, Any]:
        """The stats and how many children wait ready, for `_health`."""
        with self._lock:
            return {**dataclasses.asdict(self.stats), "ready": len(self._ready)}

    def run(self, kind: str, request: msgspec.Struct, limits: Limits) -> dict[str, Any] | list[Any]:
        """The reply (as builtins) of `request` run by a child within `limits`; an RpcError otherwise."""
        child = self._take()
        with self._lock:
            self.stats.solving += 1
        try:
            return self._exchange(child, kind, request, limits)
        finally:
            with self._lock:
                self.stats.solving -= 1
                self.stats.ended += 1

    def _exchange(self, child: _Child, kind: str, request: msgspec.Struct, limits: Limits) -> dict[str, Any] | list[Any]:
        proc = child.proc
        assert proc.stdin is not None and proc.stdout is not None
        deadline = time.monotonic() + limits.time_s
        try:
            write_frame(proc.stdin, [kind, request, limits.time_s, limits.memory_mb])
            answer = read_frame(proc.stdout) if _readable(proc.stdout.fileno(), deadline) else None
        except (BrokenPipeError, EOFError):
            peak_mb, code = _stop(proc)  # it died: the kernel's kill, or no room left even to answer
            self.stats.last_peak_mb = peak_mb
            if code == -9 or peak_mb >= limits.memory_mb:
                raise RpcError("no_solution", _memory_limit(limits.memory_mb)) from None
            raise RpcError("internal", f"the solve process ended without an answer (exit code {code})") from None
        if answer is None:
            self.stats.last_peak_mb, _ = _stop(proc)
            self.stats.stopped += 1
            raise RpcError("no_solution", f"time limit of {limits.time_s:g} s reached; the solve was stopped")
        status, body, message, self.stats.last_peak_mb, rss_mb = answer
        self._give_back(child, message != _memory_limit(limits.memory_mb), rss_mb - child.idle_mb)
        if status == "error":
            raise RpcError(body, message)
        return body

    def _give_back(self, child: _Child, sound: bool, growth_mb: float) -> None:
        """Keep a child for the next request while it is sound and near its idle size; else stop it."""
        with self._lock:
            keep = sound and growth_mb <= REUSE_GROWTH_MB and not self._closed and len(self._ready) < self.spares
            if keep:
                self._ready.append(child)
        if not keep:
            _stop(child.proc)
            self._refill()

    def _take(self) -> _Child:
        """A started child: one kept ready, else a new one (waited for); a spare is started again behind."""
        with self._lock:
            child = self._ready.pop() if self._ready else None
        self._refill()
        return child if child is not None else _start()

    def _refill(self) -> None:
        with self._lock:
            wanted = self.spares - len(self._ready) - self._starting
            if self._closed or wanted <= 0:
                return
            self._starting += wanted
        for _ in range(wanted):
            threading.Thread(target=self._start_spare, name="planner-spare", daemon=True).start()

    def _start_spare(self) -> None:
        try:
            child: _Child | None = _start()
        except RpcError:
            child = None  # the next request starts its own and says why
        with self._lock:
            self._starting -= 1
            if child is not None and not self._closed and len(self._ready) < self.spares:
                self._ready.append(child)
                child = None
        if child is not None:
            _stop(child.proc)

    def close(self) -> None:
        """Stop the children kept ready (a running solve ends with its request)."""
        with self._lock:
            self._closed = True
            ready, self._ready = self._ready, []
        for child in ready:
            _stop(child.proc)


def _start() -> _Child:
    """A child that is ready for a request."""
    proc = subprocess.Popen([sys.executable, "-m", "services.planner.worker", str(os.getpid())], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, bufsize=0)
    assert proc.stdout is not None
    try:
        if _readable(proc.stdout.fileno(), time.monotonic() + START_S):
            hello, idle_mb = read_frame(proc.stdout)
            if hello == "ready":
                return _Child(proc, idle_mb)
    except (EOFError, ValueError):
        pass
    _stop(proc)
    raise RpcError("unavailable", f"the planner's solve process did not start within {START_S:g} s")


def _readable(fd: int, deadline: float) -> bool:
    """Wait until `fd` has something to read (or its end) before `deadline`; whether it has."""
    while (left := deadline - time.monotonic()) > 0:
        if select.select([fd], [], [], left)[0]:
            return True
    return False


def _stop(proc: subprocess.Popen[bytes]) -> tuple[float, int]:
    """Kill the child and wait for it; its peak resident memory (MB) and exit code (negative: the signal)."""
    with contextlib.suppress(ProcessLookupError):
        os.kill(proc.pid, signal.SIGKILL)  # not proc.kill(): it reaps a child that already ended, and its usage with it
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    for pipe in (proc.stdin, proc.stdout):
        if pipe is not None:
            with contextlib.suppress(OSError):
                pipe.close()
    return usage.ru_maxrss / 1024, proc.returncode


if __name__ == "__main__":
    main()
