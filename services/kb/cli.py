"""The kb service's commands: `srs kb sparql|reset` against a running KB, and `srs bench kb`.
Imports only click at module level."""

from __future__ import annotations

import click

from shared.zenoh_cli import ZenohOptions, zenoh_options


@click.group("kb")
def kb() -> None:
    """Ask or reset the semantic knowledge base of a running system."""


@kb.command()
@click.argument("query")
@zenoh_options()
@click.option("--max-rows", default=100, show_default=True, help="Rows to return at most.")
def sparql(query: str, zenoh: ZenohOptions, max_rows: int) -> None:
    """Run a read-only SELECT or ASK (prefixes srs:, map:, rdf:, rdfs:, owl:, xsd: are declared)."""
    from services.kb.remote import print_sparql

    print_sparql(zenoh, query, max_rows)


@kb.command()
@click.argument("map_name", metavar="MAP")
@zenoh_options()
def reset(map_name: str, zenoh: ZenohOptions) -> None:
    """Load shipped map MAP (ipa-kitchen, milan-home, salford-house) with its objects, robot at home."""
    from services.kb.remote import print_reset

    print_reset(zenoh, map_name)


@click.command("kb")
@click.option("-n", "--samples", default=2000, show_default=True, help="location_of calls per measurement")
@click.option("--updates", default=1000, show_default=True, help="durable updates to time")
@click.option("--zenoh/--no-zenoh", default=True, show_default=True, help="also measure over a loopback Zenoh router")
def bench(samples: int, updates: int, zenoh: bool) -> None:
    """location_of p50/p99 in-process (vs the raw disk store) and over Zenoh; durable updates/s (vs raw fsync)."""
    from services.kb.bench import bench_kb

    bench_kb(samples, updates, zenoh)


commands: list[click.Command] = [kb]
benches: list[click.Command] = [bench]
