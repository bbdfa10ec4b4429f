"""`srs replay FILE --serve NAME`: stand in for a service by answering from the log.

A request is matched to a recorded one of the same method by its canonical JSON; identical requests
get the recorded replies in their recorded order (the last one repeats). An unmatched request gets
a `not_found` error that says so.
"""

from __future__ import annotations

import functools
import json
import threading
from collections import defaultdict
from collections.abc import Iterable

import msgspec

from shared.replay.log_reader import Recorded, canonical
from shared.rpc import MAX_REQUEST_BYTES, RpcError
from shared.service import Build, ServiceContext


class RecordedAnswers:
    """The recorded replies of one service, by method and request."""

    def __init__(self, service: str, messages: Iterable[Recorded]) -> None:
        self.service = service
        self._answers: dict[str, dict[str, list[dict]]] = defaultdict(lambda: defaultdict(list))
        self._served: dict[tuple[str, str], int] = defaultdict(int)
        self._lock = threading.Lock()
        for m in messages:
            if m.is_exchange:
                ex = m.exchange()
                if ex["callee"] == service and ex["outcome"] in ("ok", "error") and not ex["method"].startswith("_"):
                    self._answers[ex["method"]][canonical(ex["request"])].append(ex)

    @property
    def methods(self) -> list[str]:
        return sorted(self._answers)

    def answer(self, method: str, request: bytes) -> msgspec.Raw:
        """The recorded reply to this request (raises the recorded error, or not_found)."""
        key = canonical(json.loads(request))
        candidates = self._answers[method].get(key)
        if not candidates:
            raise RpcError("not_found", f"replay stand-in for {self.service}: no recorded {method} with this request")
        with self._lock:
            i = self._served[(method, key)]
            self._served[(method, key)] = i + 1
        ex = candidates[min(i, len(candidates) - 1)]
        if ex["outcome"] == "error":
            raise RpcError(ex["error"]["code"], ex["error"]["message"])
        return msgspec.Raw(json.dumps(ex["reply"]).encode())

    def answer_raw(self, method: str, request: msgspec.Raw) -> msgspec.Raw:
        """`answer` for a request as the server decodes it."""
        return self.answer(method, bytes(request))


def standin_build(answers: RecordedAnswers) -> Build:
    """A build function that serves every recorded method of the service from `answers`."""
    def build(ctx: ServiceContext) -> None:
        for method in answers.methods:
            ctx.server.add(method, msgspec.Raw, msgspec.Raw, functools.partial(answers.answer_raw, method),
                           max_bytes=MAX_REQUEST_BYTES)  # whatever the recorded service took
    return build
