"""What a robot + server deployment sends over the link between them, from a recorded log: the calls whose caller
and callee run on different hosts (request and reply payload bytes per method), the exchange records the robot's
processes send to the server's recorder, and the robot's publications the recorder subscribes to.

Hosts come from the registry (`host` of each service); callers that are no service (`srs fetch`, the demo) are
taken to run on the robot, where a user starts a task. Bytes are payloads as recorded (JSON), not counting
Zenoh's framing, attachments or TCP/IP headers.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

from shared.launcher.registry import RECORDER, ServiceSpec
from shared.replay.log_reader import read


def _host(name: str, hosts: dict[str, str]) -> str:
    return hosts.get(name, "robot")


def link_traffic(path: Path, specs: list[ServiceSpec]) -> dict[str, Any]:
    """Per method crossing the link: calls, request and reply bytes; records and publications from the robot."""
    hosts = {s.name: s.host for s in specs} | {RECORDER: "server"}
    calls: dict[str, dict[str, int]] = defaultdict(lambda: {"calls": 0, "request_bytes": 0, "reply_bytes": 0})
    records = {"records": 0, "bytes": 0}
    publications: dict[str, dict[str, int]] = defaultdict(lambda: {"messages": 0, "bytes": 0})
    for r in read(path):
        if r.is_exchange:
            e = r.exchange()
            caller, callee = _host(e["caller"], hosts), _host(e["callee"], hosts)
            if caller == "robot":  # the record itself travels from the robot to the server's recorder
                records["records"] += 1
                records["bytes"] += len(r.data)
            if caller != callee:
                row = calls[f"{e['callee']}/{e['method']}"]
                row["calls"] += 1
                row["request_bytes"] += len(_json(e.get("request")))
                row["reply_bytes"] += len(_json(e.get("reply")))
        else:
            service = r.topic.split("/")[2] if r.topic.count("/") >= 3 else ""
            if _host(service, hosts) == "robot":
                row = publications[r.topic]
                row["messages"] += 1
                row["bytes"] += len(r.data)
    total = (sum(c["request_bytes"] + c["reply_bytes"] for c in calls.values()) + records["bytes"]
             + sum(p["bytes"] for p in publications.values()))
    return {"file": str(path), "calls": dict(sorted(calls.items())), "records": records,
            "publications": dict(sorted(publications.items())), "total_bytes": total}


def _json(value: Any) -> bytes:
    """A recorded payload back to its JSON bytes (null when there was none)."""
    import json

    return b"" if value is None else json.dumps(value, separators=(",", ":")).encode()
