"""Read-only SPARQL with a row cap and a time cap that cannot take the KB down.

Queries run in a child process (services.kb.sparql_worker) on a copy of the store, refreshed
when the KB's version changes; a query past its deadline is ended by killing that child, which
the next query replaces. Updates, CONSTRUCT/DESCRIBE and federated SERVICE calls are refused by
parsing in the child (services.kb.sparql_check, under the same time cap, so no query text can hold the
KB's own threads), and the child has no network at all (services.kb.no_network).
"""

from __future__ import annotations

import select
import subprocess
import sys
import threading
from typing import IO

import msgspec

from services.kb.errors import KbError, QueryCrashed, QueryTimeout
from shared.frames import read_frame, write_frame
from shared.messages.kb import SparqlReply

Snapshot = tuple[int, bytes]


def _pipes(proc: subprocess.Popen[bytes]) -> tuple[IO[bytes], IO[bytes]]:
    """The child's stdin and stdout, which Popen was asked to make pipes."""
    assert proc.stdin is not None and proc.stdout is not None
    return proc.stdin, proc.stdout



class SparqlSandbox:
    """One child process answering read-only queries, one query at a time, each within `timeout_s`."""

    def __init__(self, timeout_s: float, row_cap: int) -> None:
        self.timeout_s = timeout_s
        self.row_cap = row_cap
        self._lock = threading.Lock()
        self._proc: subprocess.Popen[bytes] | None = None
        self._loaded: int | None = None

    def _start(self) -> subprocess.Popen[bytes]:
        proc = subprocess.Popen([sys.executable, "-m", "services.kb.sparql_worker"],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)
        if (hello := read_frame(_pipes(proc)[1])) != "ready":
            proc.kill()
            proc.wait()
            raise QueryCrashed(f"the query process did not start: {hello}")
        self._proc, self._loaded = proc, None
        return proc

    def _stop(self) -> None:
        if self._proc is not None:
            self._proc.kill()
            self._proc.wait()
            for pipe in _pipes(self._proc):
                pipe.close()
        self._proc, self._loaded = None, None

    def run(self, query: str, max_rows: int, snapshot: Snapshot) -> SparqlReply:
        """Answer `query` against `snapshot` (version, N-Quads); bad_request and timeout as typed errors."""
        if max_rows < 0:
            raise KbError(f"max_rows must be at least 0, got {max_rows}")
        version, data = snapshot
        with self._lock:
            to_child, from_child = _pipes(self._proc or self._start())
            try:
                write_frame(to_child, [data if self._loaded != version else None, query, min(max_rows, self.row_cap)])
                ready, _, _ = select.select([from_child], [], [], self.timeout_s)
                if not ready:
                    self._stop()
                    raise QueryTimeout(f"the query ran longer than {self.timeout_s:g} s and was stopped")
                answer = read_frame(from_child)
            except (EOFError, BrokenPipeError):
                self._stop()
                raise QueryCrashed("the query process died; it is restarted for the next query") from None
            self._loaded = version
        if answer[0] == "error":
            raise KbError(answer[2], answer[1])
        return msgspec.convert(answer[1], SparqlReply)

    def close(self) -> None:
        """Stop the child process."""
        with self._lock:
            self._stop()
