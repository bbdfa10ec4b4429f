"""What `srs kb ...` does: call a running kb service over the router and print the answer."""

from __future__ import annotations

from typing import TypeVar

import click
import msgspec
from rich.console import Console
from rich.table import Table

from shared.messages.kb import Reset, ResetReply, SparqlReply, SparqlRequest
from shared.rpc import Client, RpcError
from shared.zenoh_cli import ZenohOptions

T = TypeVar("T")


def _call(zenoh: ZenohOptions, method: str, request: msgspec.Struct, reply_type: type[T]) -> T:
    session = zenoh.open_client()
    try:
        return Client(session, "cli").call("kb", method, request, reply_type)
    except RpcError as exc:
        raise click.ClickException(f"{exc.code}: {exc.message}") from exc
    finally:
        session.close()


def print_sparql(zenoh: ZenohOptions, query: str, max_rows: int) -> None:
    """Run a read-only query on the KB and print the rows as a table (or the ASK answer)."""
    reply = _call(zenoh, "sparql", SparqlRequest(query, max_rows), SparqlReply)
    if reply.form == "ask":
        click.echo("yes" if reply.boolean else "no")
        return
    table = Table(*reply.variables)
    for row in reply.rows:
        table.add_row(*row.terms)
    Console().print(table)
    if reply.truncated:
        click.echo(f"(truncated at {len(reply.rows)} rows)")


def print_reset(zenoh: ZenohOptions, map_name: str) -> None:
    """Load a shipped map into the KB (robot at home) and say what was loaded."""
    reply = _call(zenoh, "reset", Reset(map_name), ResetReply)
    click.echo(f"{reply.map}: {reply.furniture} furniture pieces, {reply.objects} objects (version {reply.version})")
