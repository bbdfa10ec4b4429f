"""Read-only SPARQL with a row cap and a time cap that cannot take the KB down.

Queries run in a child process (services.kb.sparql_worker) on a copy of the store, refreshed
when the KB's version changes; a query past its deadline is ended by killing that child, which
the next query replaces. Updates, CONSTRUCT/DESCRIBE and federated SERVICE calls are refused.
"""

from __future__ import annotations

import re
import select
import subprocess
import sys
import threading

import msgspec

from services.kb.sparql_worker import read_frame, write_frame
from shared.messages.kb import SparqlReply
from shared.rpc.errors import RpcError

_REFUSED = re.compile(
    r"(?<![\w:?$\-])(INSERT|DELETE|LOAD|CLEAR|CREATE|DROP|COPY|MOVE|ADD|WITH|SERVICE)(?![\w:\-])", re.IGNORECASE
)
Snapshot = tuple[int, bytes]


def refused_keyword(query: str) -> str | None:
    """The update or federation keyword `query` uses (outside IRIs, strings and comments), if any."""
    text = re.sub(r"<[^<>\s]*>", " ", query)
    text = re.sub(r"\"(?:[^\"\\\n]|\\.)*\"|'(?:[^'\\\n]|\\.)*'", " ", text)
    text = re.sub(r"#[^\n]*", " ", text)
    match = _REFUSED.search(text)
    return match.group(1).upper() if match else None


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
        read_frame(proc.stdout)
        self._proc, self._loaded = proc, None
        return proc

    def _stop(self) -> None:
        if self._proc is not None:
            self._proc.kill()
            self._proc.wait()
            self._proc.stdin.close()
            self._proc.stdout.close()
        self._proc, self._loaded = None, None

    def run(self, query: str, max_rows: int, snapshot: Snapshot) -> SparqlReply:
        """Answer `query` against `snapshot` (version, N-Quads); bad_request and timeout as typed errors."""
        keyword = refused_keyword(query)
        if keyword is not None:
            raise RpcError("bad_request", f"the sparql method is read-only: {keyword} is refused (SELECT and ASK only)")
        if max_rows < 0:
            raise RpcError("bad_request", f"max_rows must be at least 0, got {max_rows}")
        version, data = snapshot
        with self._lock:
            proc = self._proc or self._start()
            try:
                write_frame(proc.stdin, [data if self._loaded != version else None, query, min(max_rows, self.row_cap)])
                ready, _, _ = select.select([proc.stdout], [], [], self.timeout_s)
                if not ready:
                    self._stop()
                    raise RpcError("timeout", f"the query ran longer than {self.timeout_s:g} s and was stopped")
                answer = read_frame(proc.stdout)
            except (EOFError, BrokenPipeError):
                self._stop()
                raise RpcError("internal", "the query process died; it is restarted for the next query") from None
            self._loaded = version
        if answer[0] == "error":
            raise RpcError(answer[1], answer[2])
        return msgspec.convert(answer[1], SparqlReply)

    def close(self) -> None:
        """Stop the child process."""
        with self._lock:
            self._stop()
