"""Every solve in a child process of its own, so a request's limits hold in every phase (parsing, grounding,
compiling, search) by construction: the child's address space is capped (RLIMIT_AS) at its idle size plus the
request's `memory_limit_mb`, and the parent kills it at the request's `time_limit_s`. The planner's own process
only waits, so its `_health` answers meanwhile.

The parent keeps one child started ahead (`python -m services.planner.worker`: imports done, the fetch domain
parsed), so a request does not wait for an interpreter. A child serves one request and exits: it writes one ready
byte, reads the request (msgpack: [kind, request, time_s, memory_mb]) until its stdin closes, and writes the
answer (["ok", reply] or ["error", code, message]) before it exits. A child whose parent dies leaves within
PARENT_POLL_S (it watches its parent's pid), and its CPU limit (RLIMIT_CPU, the time limit plus a margin) backs that.
"""

from __future__ import annotations

import contextlib
import math
import os
import resource
import select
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
from shared.messages.planner import FetchStep, PlanReply, PlanRequest, SolveReply, SolveRequest, Step
from shared.rpc import RpcError

READY = b"+"
START_S = 60.0  # how long a child may take to start on a loaded machine
CPU_MARGIN_S = 5  # an orphaned child's CPU allowance beyond its time limit
PARENT_POLL_S = 0.2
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
        found = plan_fetch(req.obj, req.state.objects, req.state.atom_lists(), req.search, limits)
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
    """Cap this process: address space at its present size plus the memory limit; CPU at the time limit plus a
    margin (only an orphan meets it: the parent kills at the time limit)."""
    with open("/proc/self/statm") as f:
        size = int(f.read().split()[0]) * _PAGE
    resource.setrlimit(resource.RLIMIT_AS, (size + int(limits.memory_mb * 2**20), resource.RLIM_INFINITY))
    cpu = math.ceil(limits.time_s) + CPU_MARGIN_S
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))


def _leave_with(parent: int) -> None:
    """Exit at once when `parent` is no longer this process's parent (it died: nobody waits for the answer)."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def main() -> None:
    """Child side: get ready, take one request, answer it, exit."""
    threading.Thread(target=_leave_with, args=(int(sys.argv[1]),), daemon=True).start()
    fetch_domain()
    out = sys.stdout.buffer
    out.write(READY)
    out.flush()
    data = sys.stdin.buffer.read()
    if not data:
        return  # the parent closed without a request (it shut down, or died)
    kind, request, time_s, memory_mb = msgspec.msgpack.decode(data)
    limits = Limits(time_s, memory_mb)
    answer: list[Any]
    try:
        _limit_self(limits)
        answer = ["ok", _answer(kind, request, limits)]
    except DomainError as exc:
        answer = ["error", exc.code, exc.message]
    except MemoryError:
        answer = ["error", "no_solution", _memory_limit(memory_mb)]
    except Exception as exc:  # a bug: told as internal, one line
        answer = ["error", "internal", f"{type(exc).__name__}: {exc}"]
    resource.setrlimit(resource.RLIMIT_AS, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))  # room to answer
    out.write(msgspec.msgpack.encode(answer))
    out.flush()


@dataclass
class PoolStats:
    """What `_health` tells about the solves: how many run now, how many were stopped at a limit, and the peak
    resident memory of the last finished one."""

    solving: int = 0
    solved: int = 0
    stopped: int = 0
    last_peak_mb: float = 0.0


class SolverPool:
    """Runs each request in a fresh child process, keeping `spares` children started ahead."""

    def __init__(self, spares: int = 1) -> None:
        self.spares = spares
        self.stats = PoolStats()
        self._ready: list[subprocess.Popen[bytes]] = []
        self._starting = 0
        self._closed = False
        self._lock = threading.Lock()
        self._refill()

    def run(self, kind: str, request: msgspec.Struct, limits: Limits) -> dict[str, Any] | list[Any]:
        """The reply (as builtins) of `request` run by a child within `limits`; an RpcError otherwise."""
        proc = self._take()
        with self._lock:
            self.stats.solving += 1
        try:
            return self._exchange(proc, kind, request, limits)
        finally:
            with self._lock:
                self.stats.solving -= 1

    def _exchange(self, proc: subprocess.Popen[bytes], kind: str, request: msgspec.Struct,
                  limits: Limits) -> dict[str, Any] | list[Any]:
        assert proc.stdin is not None and proc.stdout is not None
        deadline = time.monotonic() + limits.time_s
        try:
            proc.stdin.write(msgspec.msgpack.encode([kind, request, limits.time_s, limits.memory_mb]))
            proc.stdin.close()
        except BrokenPipeError:
            pass  # it died before reading: told below from its empty answer
        data, in_time = _read_all(proc.stdout.fileno(), deadline)
        if not in_time:
            proc.kill()
        peak_mb, code = _reap(proc)
        with self._lock:
            self.stats.last_peak_mb = peak_mb
            self.stats.solved += 1
            self.stats.stopped += not in_time
        if not in_time:
            raise RpcError("no_solution", f"time limit of {limits.time_s:g} s reached; the solve was stopped")
        try:
            answer = msgspec.msgpack.decode(data)
        except msgspec.DecodeError:
            if code == -9 or peak_mb >= limits.memory_mb:  # killed by the kernel, or no room left even to answer
                raise RpcError("no_solution", _memory_limit(limits.memory_mb)) from None
            raise RpcError("internal", f"the solve process ended without an answer (exit code {code})") from None
        if answer[0] == "error":
            raise RpcError(answer[1], answer[2])
        return answer[1]

    def _take(self) -> subprocess.Popen[bytes]:
        """A started child: one kept ready, else a new one (waited for); the spare is started again behind."""
        with self._lock:
            proc = self._ready.pop() if self._ready else None
        self._refill()
        return proc if proc is not None else _start()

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
            proc: subprocess.Popen[bytes] | None = _start()
        except RpcError:
            proc = None  # the next request starts its own and says why
        with self._lock:
            self._starting -= 1
            if proc is not None and not self._closed:
                self._ready.append(proc)
                proc = None
        if proc is not None:
            _stop(proc)

    def close(self) -> None:
        """Stop the children kept ready (a running solve ends with its request)."""
        with self._lock:
            self._closed = True
            ready, self._ready = self._ready, []
        for proc in ready:
            _stop(proc)


def _start() -> subprocess.Popen[bytes]:
    """A child that is ready for a request."""
    proc = subprocess.Popen([sys.executable, "-m", "services.planner.worker", str(os.getpid())], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, bufsize=0)
    assert proc.stdout is not None
    ready, _, _ = select.select([proc.stdout], [], [], START_S)
    if not ready or proc.stdout.read(1) != READY:
        _stop(proc)
        raise RpcError("unavailable", f"the planner's solve process did not start within {START_S:g} s")
    return proc


def _read_all(fd: int, deadline: float) -> tuple[bytes, bool]:
    """Everything readable from `fd` until end of file, and whether that came before `deadline`."""
    parts: list[bytes] = []
    while (left := deadline - time.monotonic()) > 0:
        ready, _, _ = select.select([fd], [], [], left)
        if not ready:
            continue
        if not (part := os.read(fd, 1 << 16)):
            return b"".join(parts), True
        parts.append(part)
    return b"".join(parts), False


def _reap(proc: subprocess.Popen[bytes]) -> tuple[float, int]:
    """Wait for the child; its peak resident memory (MB) and exit code (negative: the signal that ended it)."""
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    for pipe in (proc.stdin, proc.stdout):
        if pipe is not None:
            with contextlib.suppress(OSError):
                pipe.close()
    return usage.ru_maxrss / 1024, proc.returncode


def _stop(proc: subprocess.Popen[bytes]) -> None:
    proc.kill()
    _reap(proc)


if __name__ == "__main__":
    main()
