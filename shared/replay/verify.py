"""`srs replay FILE --verify`: re-send each recorded request to the live service and diff the reply.

Requests are re-sent in recorded order, so a service whose state the log changed (the KB) walks
through the same states. Only calls that reached a service (reply or remote error) are re-sent.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import msgspec

from shared.replay.log_reader import Recorded
from shared.rpc import Client, RemoteError, RpcError


@dataclass
class Mismatch:
    """A recorded exchange whose live reply differs."""

    key: str
    id: str
    recorded: Any
    live: Any


@dataclass
class VerifyReport:
    """Counts per key, and every mismatch."""

    checked: dict[str, int] = field(default_factory=dict)
    mismatches: list[Mismatch] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.mismatches


def _outcome(reply: Any, error: dict | None) -> Any:
    return {"error": {"code": error["code"], "message": error["message"]}} if error else {"reply": reply}


def verify(client: Client, messages: Iterable[Recorded], services: Callable[[str], bool], timeout: float = 10.0,
           on_checked: Callable[[str, bool], None] = lambda key, ok: None) -> VerifyReport:
    """Re-issue the recorded requests of the services `services(name)` accepts and compare replies exactly."""
    report = VerifyReport()
    for m in messages:
        if not m.is_exchange:
            continue
        ex = m.exchange()
        if ex["method"].startswith("_") or ex["outcome"] not in ("ok", "error") or not services(ex["callee"]):
            continue
        recorded = _outcome(ex.get("reply"), ex.get("error"))
        try:
            live_reply = client.call_raw(ex["callee"], ex["method"], json.dumps(ex["request"]).encode(), msgspec.Raw, timeout)
            live = _outcome(json.loads(bytes(live_reply)), None)
        except RemoteError as exc:
            live = _outcome(None, {"code": exc.code, "message": exc.message})
        except RpcError as exc:
            live = {"unreachable": exc.message}
        same = live == recorded
        report.checked[ex["key"]] = report.checked.get(ex["key"], 0) + 1
        if not same:
            report.mismatches.append(Mismatch(ex["key"], ex["id"], recorded, live))
        on_checked(ex["key"], same)
    return report
