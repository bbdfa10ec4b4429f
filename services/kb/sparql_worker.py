"""The child process that evaluates read-only SPARQL for the KB (`python -m services.kb.sparql_worker KB_PID`).

Before anything else it arranges to be killed with the KB (no runaway query outlives it), lowers its CPU priority
and its session's (NICENESS) and takes the network away from itself (services.kb.no_network).
It holds an in-memory copy of the store, replaced when the parent sends a new snapshot, and
talks in length-prefixed msgpack frames on stdin/stdout: [snapshot or None, query, max_rows]
in; ["ok", SparqlReply] or ["error", code, message] out; a query of None only loads the snapshot
("loaded" out: how the parent readies a spare). The parent kills it at the deadline.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys

from pyoxigraph import QueryBoolean, QuerySolutions, RdfFormat, Store

from services.kb.no_network import forbid_network
from services.kb.sparql_check import check_query
from services.kb.vocabulary import PREFIXES
from shared.errors import DomainError
from shared.frames import read_frame, write_frame
from shared.messages.kb import Row, SparqlReply
from shared.orphans import die_with_parent

NICENESS = 10
"""How many steps below the KB's own CPU priority the query processes (and their sessions) run (19 is the lowest)."""


def lower_priority(parent: int) -> None:
    """Run NICENESS steps below `parent`, and so does this process's session where the kernel shares the CPU out by
    session (autogroup: a nice value only weighs against the same session's threads; the KB starts it in a new one)."""
    os.nice(NICENESS)  # from the KB's own, inherited
    with contextlib.suppress(OSError), open("/proc/self/autogroup", "w") as group:
        group.write(str(min(19, NICENESS + os.getpriority(os.PRIO_PROCESS, parent))))


def evaluate(store: Store, query: str, max_rows: int) -> SparqlReply:
    """Run a SELECT or ASK on `store` (srs:, map:, rdfs: ... predeclared), keeping at most `max_rows` rows.

    Raises SyntaxError with the parser's message for a malformed query, ValueError for other forms."""
    result = store.query(query, prefixes=PREFIXES)
    if isinstance(result, QueryBoolean):
        return SparqlReply(form="ask", boolean=bool(result))
    if not isinstance(result, QuerySolutions):
        raise ValueError("only SELECT and ASK queries are answered; CONSTRUCT and DESCRIBE are refused")
    variables = [v.value for v in result.variables]
    rows: list[Row] = []
    for solution in result:
        if len(rows) == max_rows:
            return SparqlReply(form="select", variables=variables, rows=rows, truncated=True)
        rows.append(Row(["" if solution[v] is None else str(solution[v]) for v in variables]))
    return SparqlReply(form="select", variables=variables, rows=rows)


def main() -> None:
    """Serve queries from stdin until it closes."""
    parent = int(sys.argv[1])
    die_with_parent(parent, signal.SIGKILL)
    lower_priority(parent)
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    try:
        forbid_network()
    except OSError as exc:
        write_frame(stdout, f"no sandbox: {exc}")  # fail closed: the parent refuses to use this process
        return
    store = Store()
    write_frame(stdout, "ready")
    while True:
        try:
            snapshot, query, max_rows = read_frame(stdin)
        except EOFError:
            return
        if snapshot is not None:
            store = Store()
            store.load(snapshot, RdfFormat.N_QUADS)
        if query is None:
            write_frame(stdout, "loaded")
            continue
        try:
            check_query(query, PREFIXES)
            write_frame(stdout, ["ok", evaluate(store, query, max_rows)])
        except DomainError as exc:  # refused by the parse: read-only, no SERVICE
            write_frame(stdout, ["error", exc.code, exc.message])
        except (SyntaxError, OSError, ValueError, TypeError) as exc:
            write_frame(stdout, ["error", "bad_request", f"{type(exc).__name__}: {exc}"])


if __name__ == "__main__":
    main()
