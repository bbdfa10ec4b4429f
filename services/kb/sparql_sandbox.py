"""Read-only SPARQL with a row cap and a time cap that cannot take the KB down, nor its reads' CPU.

Queries run in a child process (services.kb.sparql_worker) on a copy of the store, refreshed
when the KB's version changes; a query past its deadline is ended by killing that child. A spare
child is kept started ahead and loaded with the store the last query saw, so the query after a kill
neither waits for a process start nor reloads the store; the children run at a lower CPU priority
(services.kb.sparql_worker.NICENESS), so a runaway query takes what the KB's own reads leave. They lower it
themselves once started, so the KB starts them without a fork of its own (no preexec_fn: no copy of its
address space made while it holds the interpreter). Updates, CONSTRUCT/DESCRIBE
and federated SERVICE calls are refused by parsing in the child (services.kb.sparql_check, under the
same time cap, so no query text can hold the KB's own threads), and the child has no network at all
(services.kb.no_network).
"""

from __future__ import annotations

import os
import select
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass
from typing import IO, Any

import msgspec

from services.kb.errors import KbError, QueryCrashed, QueryTimeout
from shared.frames import read_frame, write_frame
from shared.messages.kb import SparqlReply

Snapshot = tuple[int, bytes]

START_S = 60.0
"""Seconds a query process may take to start or to load the store before it is given up."""
STARVED_FACTOR = 10.0
"""A query's time cap counts the CPU its process spends, so a busy machine, which gives the lowered process little,
does not stop every query; a process starved even so is given up after this many times the cap in wall time."""
REPLY_MARGIN_S = 0.25
"""A query whose caller said how long it waits is given up this long before then, so the caller hears why."""
_TICKS = os.sysconf("SC_CLK_TCK")


def _pipes(proc: subprocess.Popen[bytes]) -> tuple[IO[bytes], IO[bytes]]:
    """The child's stdin and stdout, which Popen was asked to make pipes."""
    assert proc.stdin is not None and proc.stdout is not None
    return proc.stdin, proc.stdout


class _Worker:
    """One query process and the version of the store it holds (None: empty)."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "services.kb.sparql_worker", str(os.getpid())],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0, start_new_session=True)
        self.loaded: int | None = None
        try:
            hello = self.answer(START_S)
        except (EOFError, QueryTimeout):
            hello = f"no answer within {START_S:g} s"
        if hello != "ready":
            self.stop()
            raise QueryCrashed(f"the query process did not start: {hello}")

    def send(self, snapshot: bytes | None, query: str | None, max_rows: int) -> None:
        """One request: load `snapshot` first if given, then answer `query` (None: only load)."""
        write_frame(_pipes(self.proc)[0], [snapshot, query, max_rows])

    def cpu_s(self) -> float:
        """The CPU seconds (user and system) the child has spent so far, from /proc; 0 once it is gone."""
        try:
            with open(f"/proc/{self.proc.pid}/stat", "rb") as stat:
                fields = stat.read().rsplit(b")", 1)[1].split()
        except OSError:
            return 0.0
        return (int(fields[11]) + int(fields[12])) / _TICKS

    def answer_within_cpu(self, cpu_s: float, until: float | None) -> Any:
        """The next frame from the child; QueryTimeout once it spent `cpu_s` of CPU waiting for it (or, starved,
        STARVED_FACTOR times that in wall time), or at time.monotonic() `until` (the caller's limit), EOFError if it
        died."""
        out = _pipes(self.proc)[1]
        spent, starved = self.cpu_s(), time.monotonic() + STARVED_FACTOR * cpu_s
        while not select.select([out], [], [], min(0.05, cpu_s))[0]:
            if self.cpu_s() - spent >= cpu_s:
                raise QueryTimeout(f"the query used more than {cpu_s:g} s of CPU and was stopped")
            if time.monotonic() >= starved:
                raise QueryTimeout(f"the query got too little CPU to finish within {STARVED_FACTOR * cpu_s:g} s and was stopped")
            if until is not None and time.monotonic() >= until:
                raise QueryTimeout("the query was not done by the time its caller gives up, and was stopped")
        return read_frame(out)

    def answer(self, timeout_s: float) -> Any:
        """The next frame from the child; QueryTimeout if none comes within `timeout_s`, EOFError if it died."""
        out = _pipes(self.proc)[1]
        if not select.select([out], [], [], timeout_s)[0]:
            raise QueryTimeout(f"the query ran longer than {timeout_s:g} s and was stopped")
        return read_frame(out)

    def load(self, snapshot: Snapshot) -> None:
        """Hold `snapshot`'s store from now on (off any request's path: the spare's refresh)."""
        self.send(snapshot[1], None, 0)
        if self.answer(START_S) != "loaded":
            raise EOFError("the query process did not load the store")
        self.loaded = snapshot[0]

    def stop(self) -> None:
        """Kill the child and reap it."""
        self.proc.kill()
        self.proc.wait()
        for pipe in _pipes(self.proc):
            pipe.close()


@dataclass
class SandboxStats:
    """What `_health` tells about the query processes: how many were started and stopped (a query past its cap, or
    one that died), how many queries had to load the store on their own path, the processes' pids (0: none) and the
    version of the store the spare holds (-1: none)."""

    started: int = 0
    stopped: int = 0
    loads_on_request: int = 0
    pid: int = 0
    spare_pid: int = 0
    spare_version: int = -1


class SparqlSandbox:
    """One child process answering read-only queries, one query at a time, each within `timeout_s` of its CPU, and
    a spare."""

    def __init__(self, timeout_s: float, row_cap: int) -> None:
        self.timeout_s = timeout_s
        self.row_cap = row_cap
        self.stats = SandboxStats()
        self._lock = threading.Lock()  # one query at a time
        self._active: _Worker | None = None
        self._spare_changed = threading.Condition()  # guards what follows; the keeper waits on it
        self._spare: _Worker | None = None
        self._wanted: Snapshot | None = None  # the store the spare should hold: the one the last query saw
        self._failure: str | None = None  # why the keeper could not make a spare (it tries again when asked)
        self._keeper: threading.Thread | None = None
        self._closed = False

    def status(self) -> dict[str, Any]:
        """The stats, for `_health`."""
        with self._spare_changed:
            spare = self._spare
            self.stats.spare_pid = spare.proc.pid if spare is not None else 0
            self.stats.spare_version = spare.loaded if spare is not None and spare.loaded is not None else -1
            return asdict(self.stats)

    def run(self, query: str, max_rows: int, snapshot: Snapshot, deadline: float | None = None) -> SparqlReply:
        """Answer `query` against `snapshot` (version, N-Quads); bad_request and timeout as typed errors. `deadline`:
        when (time.monotonic()) the caller gives up: neither the wait for a query process nor the query outlasts it."""
        if max_rows < 0:
            raise KbError(f"max_rows must be at least 0, got {max_rows}")
        version, data = snapshot
        until = None if deadline is None else deadline - REPLY_MARGIN_S
        with self._lock:
            self._want(snapshot)
            worker = self._active or self._take(until)
            self._active, self.stats.pid = worker, worker.proc.pid
            if worker.loaded != version:
                self.stats.loads_on_request += 1
            try:
                worker.send(data if worker.loaded != version else None, query, min(max_rows, self.row_cap))
                answer = worker.answer_within_cpu(self.timeout_s, until)
            except QueryTimeout:
                self._drop_active()
                raise
            except (EOFError, BrokenPipeError):
                self._drop_active()
                raise QueryCrashed("the query process died; the next query has another") from None
            worker.loaded = version
        if answer[0] == "error":
            raise KbError(answer[2], answer[1])
        return msgspec.convert(answer[1], SparqlReply)

    def _drop_active(self) -> None:
        """Kill the process of the query that overran or died (caller holds the query lock)."""
        if self._active is not None:
            self._active.stop()
            self.stats.stopped += 1
        self._active, self.stats.pid = None, 0

    def _want(self, snapshot: Snapshot) -> None:
        """Tell the keeper which store the spare should hold."""
        with self._spare_changed:
            if self._wanted is None or self._wanted[0] != snapshot[0]:
                self._wanted = snapshot
                self._spare_changed.notify_all()

    def _take(self, until: float | None) -> _Worker:
        """The spare (waited for if it is still starting, as long as the query's wall-time cap and at most until
        time.monotonic() `until`); the keeper starts the next one behind it."""
        wait_s = STARVED_FACTOR * self.timeout_s
        if until is not None:
            wait_s = max(0.0, min(wait_s, until - time.monotonic()))
        with self._spare_changed:
            if self._keeper is None:
                self._keeper = threading.Thread(target=self._keep, name="kb-sparql-spare", daemon=True)
                self._keeper.start()
            self._failure = None
            self._spare_changed.notify_all()
            if not self._spare_changed.wait_for(lambda: self._spare is not None or self._failure is not None or self._closed,
                                                wait_s):
                raise QueryTimeout(f"no query process was ready within {wait_s:.2g} s (one is starting); try again")
            worker, self._spare = self._spare, None
            if worker is None:
                raise QueryCrashed(f"the query process did not start: {self._failure or 'the KB is closing'}")
            self._spare_changed.notify_all()
            return worker

    def _spare_due(self) -> bool:
        """Whether the keeper has work: no spare (and no failure since the last ask), or one holding an old store."""
        if self._spare is None:
            return self._failure is None
        return self._wanted is not None and self._spare.loaded != self._wanted[0]

    def _keep(self) -> None:
        """The keeper thread: start a spare whenever there is none, and load it with the store the queries see."""
        while True:
            with self._spare_changed:
                self._spare_changed.wait_for(lambda: self._closed or self._spare_due())
                if self._closed:
                    return
                spare, self._spare, wanted = self._spare, None, self._wanted  # out of reach while worked on
            failure, started = None, spare is None
            try:
                spare = spare or _Worker()
                if wanted is not None and spare.loaded != wanted[0]:
                    spare.load(wanted)
            except QueryCrashed as exc:
                spare, failure, started = None, exc.message, False
            except (EOFError, BrokenPipeError, QueryTimeout):
                assert spare is not None
                spare.stop()
                spare, failure = None, "the spare query process died while loading the store"
            except OSError as exc:  # no process could be made (no memory, no pids left)
                spare, failure, started = None, f"{type(exc).__name__}: {exc}", False
            with self._spare_changed:
                self._spare, self._failure = spare, failure
                self.stats.started += started
                self._spare_changed.notify_all()

    def close(self) -> None:
        """Stop the child processes (a running query ends first, within its cap)."""
        with self._lock:
            if self._active is not None:
                self._active.stop()
                self._active = None
        with self._spare_changed:
            self._closed = True
            self._spare_changed.notify_all()
            keeper = self._keeper
        if keeper is not None:
            keeper.join(START_S)
        with self._spare_changed:
            if self._spare is not None:
                self._spare.stop()
                self._spare = None
