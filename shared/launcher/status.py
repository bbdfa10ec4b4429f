"""`srs status`: liveliness tokens, the launcher's process table and each service's health."""

from __future__ import annotations

from typing import Any

import msgspec
import zenoh

from shared.liveliness import alive_instances, alive_services
from shared.messages.backbone import Health, HealthRequest
from shared.messages.launcher import LauncherStatus, StatusRequest
from shared.rpc import Client, RpcError
from shared.zenoh_cli import ZenohOptions


def collect(options: ZenohOptions, session: zenoh.Session | None = None, expected: list[str] | None = None) -> dict[str, Any]:
    """Everything `srs status` shows, as plain data; `expected` are the services that should be alive (listed
    even when they are not) and `missing` those of them that are not."""
    own = session is None
    s = options.open_client() if session is None else session
    try:
        alive = sorted(alive_services(s))
        found = alive_instances(s)
        instances = sorted(f"{name}#{i}" for name, i in found if name != "launcher")
        client = Client(s, "srs-status")
        launchers = []
        for i in sorted(i for name, i in found if name == "launcher"):  # one per host
            try:
                launchers.append(msgspec.to_builtins(client.call_instance("launcher", i, "status", StatusRequest(),
                                                                          LauncherStatus, timeout=1.0)))
            except RpcError:
                pass
        launcher = {**launchers[0], "processes": [p for one in launchers for p in one["processes"]]} if launchers else None
        health = {}
        for name in alive:
            try:
                health[name] = msgspec.to_builtins(client.call(name, "_health", HealthRequest(), Health, timeout=2.0))
            except RpcError as exc:
                health[name] = {"error": exc.message}
        missing = [n for n in expected or [] if n not in alive]
        return {"endpoint": options.listen if session is not None else options.connect, "alive": alive, "instances": instances,
                "expected": list(expected or []), "missing": missing, "launcher": launcher,
                "launchers": launchers, "health": health}
    finally:
        if own:
            s.close()


def render(report: dict[str, Any]) -> None:
    """A table: one row per service."""
    from rich.console import Console
    from rich.table import Table

    listed = (report["launcher"] or {}).get("processes", [])
    procs = {n: p for p in listed for n in p.get("serves") or [p["name"]]}  # a process serving several: a row each
    replicated = {n.split("#")[0] for n in procs if "#" in n}  # one row per replica, named service#instance
    names = sorted(set(procs) | ((set(report["alive"]) | set(report.get("expected", []))) - replicated))
    instances = set(report.get("instances", ()))
    t = Table(title=f"srs services on {report['endpoint']}",
              caption="sent/dropped: exchange records for the recorder (its own row: dropped on its queue + lost in transit)")
    for col in ("service", "alive", "pid", "uptime", "restarts", "sent", "dropped"):
        t.add_column(col)
    for n in names:
        h, p = ({} if "#" in n else report["health"].get(n, {})), procs.get(n, {})
        dropped = h.get("records_dropped", "")
        if n == "recorder" and "extra" in h:
            dropped = f"{h['extra'].get('dropped', 0)}+{h['extra'].get('gaps', 0)}"  # queue full + lost in transit
        t.add_row(n, "yes" if n in report["alive"] or n in instances else "[red]no[/red]", str(h.get("pid", p.get("pid", ""))),
                  f"{h['uptime_s']:.1f} s" if "uptime_s" in h else "", str(p.get("restarts", "")),
                  str(h.get("records_sent", "")), str(dropped))
    console = Console()
    console.print(t)
    for n in names:  # a coordinator's task: running, taken up after a stop or crash under it, or interrupted
        if task := (report["health"].get(n, {}).get("extra") or {}).get("task"):
            console.print(f"{n}: task {task}", highlight=False)
