"""`srs replay FILE --verify`: re-send each recorded request to the live service and diff the reply.

Requests are re-sent in recorded order, so a service whose state the log changed (the KB) walks
through the same states. Only calls that reached a service (reply or remote error) are re-sent.

One field depends on history rather than on the requests: a reply's `version` (the KB counts every change
since its store was created, across resets). Versions are therefore compared relative to the first one each
service answers in the run: recorded v - recorded v0 against live v - live v0. So a log verifies against a
system that ran other tasks before, not only against a fresh one.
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


class VersionBases:
    """The first `version` each service answered, recorded and live: what later versions are counted from."""

    def __init__(self) -> None:
        self._bases: dict[str, tuple[int, int]] = {}

    def relative(self, service: str, recorded: Any, live: Any) -> tuple[Any, Any]:
        """Both outcomes with a reply's `version` made relative to the service's first one (others unchanged)."""
        rec, liv = _version(recorded), _version(live)
        if rec is None or liv is None:
            return recorded, live
        base_rec, base_live = self._bases.setdefault(service, (rec, liv))
        return _with_version(recorded, rec - base_rec), _with_version(live, liv - base_live)


def _version(outcome: Any) -> int | None:
    reply = outcome.get("reply") if isinstance(outcome, dict) else None
    version = reply.get("version") if isinstance(reply, dict) else None
    return version if isinstance(version, int) else None


def _with_version(outcome: dict[str, Any], version: int) -> dict[str, Any]:
    return {**outcome, "reply": {**outcome["reply"], "version": version}}


def verify(client: Client, messages: Iterable[Recorded], services: Callable[[str], bool], timeout: float = 10.0,
           on_checked: Callable[[str, bool], None] = lambda key, ok: None) -> VerifyReport:
    """Re-issue the recorded requests of the services `services(name)` accepts and compare replies exactly (a
    `version` relative to the service's first, see the module docstring)."""
    report = VerifyReport()
    bases = VersionBases()
    seen: set[str] = set()
    for m in messages:
        if not m.is_exchange:
            continue
        ex = m.exchange()
        if ex["method"].startswith("_") or ex["outcome"] not in ("ok", "error") or not services(ex["callee"]):
            continue
        if ex["id"] in seen:  # both ends' records of one call, written apart when they were not joined in time
            continue
        seen.add(ex["id"])
        recorded = _outcome(ex.get("reply"), ex.get("error"))
        try:
            live_reply = client.call_raw(ex["callee"], ex["method"], json.dumps(ex["request"]).encode(), msgspec.Raw, timeout)
            live = _outcome(json.loads(bytes(live_reply)), None)
        except RemoteError as exc:
            live = _outcome(None, {"code": exc.code, "message": exc.message})
        except RpcError as exc:
            live = {"unreachable": exc.message}
        recorded, live = bases.relative(ex["callee"], recorded, live)
        same = live == recorded
        report.checked[ex["key"]] = report.checked.get(ex["key"], 0) + 1
        if not same:
            report.mismatches.append(Mismatch(ex["key"], ex["id"], recorded, live))
        on_checked(ex["key"], same)
    return report
