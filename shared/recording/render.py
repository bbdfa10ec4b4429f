"""Tables for `srs log info`."""

from __future__ import annotations

import sys
from typing import Any


def render_summary(summary: dict[str, Any]) -> None:
    """Channels with counts and latencies, then the time range and recorder metadata."""
    from rich.console import Console
    from rich.table import Table

    t = Table(title=summary["file"])
    for col in ("topic", "schema", "count", "p50 ms", "p99 ms", "outcomes"):
        t.add_column(col)
    for c in summary["channels"]:
        t.add_row(c["topic"], c["schema"], str(c["count"]), f"{c['p50_ms']:.2f}" if "p50_ms" in c else "",
                  f"{c['p99_ms']:.2f}" if "p99_ms" in c else "",
                  ", ".join(f"{k} {v}" for k, v in c.get("outcomes", {}).items()))
    # In a pipe or CI, Rich would fit the table to 80 columns and cut the topics: print whole lines instead.
    con = Console() if sys.stdout.isatty() else Console(width=100_000)
    con.print(t)
    if summary["start_ns"] is not None:
        con.print(f"{summary['messages']} messages over {(summary['end_ns'] - summary['start_ns']) / 1e9:.3f} s")
    for name, meta in summary["metadata"].items():
        con.print(f"metadata {name}: {meta}")


def render_traffic(report: dict[str, Any]) -> None:
    """`srs log traffic`: one row per method called across the link, then records and publications."""
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"robot-server link: {report['file']}")
    for col in ("what", "count", "request B", "reply B", "bytes"):
        t.add_column(col)
    for method, c in report["calls"].items():
        t.add_row(method, str(c["calls"]), str(c["request_bytes"]), str(c["reply_bytes"]),
                  str(c["request_bytes"] + c["reply_bytes"]))
    t.add_row("exchange records to the recorder", str(report["records"]["records"]), "", "", str(report["records"]["bytes"]))
    for topic, p in report["publications"].items():
        t.add_row(topic, str(p["messages"]), "", "", str(p["bytes"]))
    t.add_row("total", "", "", "", str(report["total_bytes"]))
    con = Console() if sys.stdout.isatty() else Console(width=100_000)
    con.print(t)
