"""What the robot did during a run, read from the coordinator's exchange records on their way to the recorder
(srs-rec/v1/coordinator): the paths the base drove and what the simulator said was on the tray."""

from __future__ import annotations

import threading
from dataclasses import dataclass

import msgspec
import zenoh

from shared.geometry import Point2
from shared.keys import method_key, record_key
from shared.messages.sim import NavigateReply, PutOnTrayReply

NAVIGATE = method_key("sim", "navigate")
PUT_ON_TRAY = method_key("sim", "put_on_tray")


class _Record(msgspec.Struct):
    """The fields of an Exchange record a trace reads (the reply is kept raw: it may be absent)."""

    key: str
    outcome: str
    reply: msgspec.Raw | msgspec.UnsetType = msgspec.UNSET


@dataclass(frozen=True)
class Trace:
    """One run's calls as the records told them: how many, the driven paths in order, the tray after loading."""

    calls: int
    paths: list[list[tuple[float, float]]]
    tray: list[str]


class CallTrace:
    """Collects the coordinator's exchange records until taken; one run at a time (there is one robot)."""

    def __init__(self, session: zenoh.Session) -> None:
        self._decode = msgspec.json.Decoder(_Record).decode
        self._cond = threading.Condition()
        self._calls = 0
        self._paths: list[list[tuple[float, float]]] = []
        self._tray: list[str] = []
        self._subscriber = session.declare_subscriber(record_key("coordinator"), self._on_record)

    def _on_record(self, sample: zenoh.Sample) -> None:
        """Count the record; keep a successful navigate's path and put_on_tray's tray."""
        ex = self._decode(sample.payload.to_bytes())
        with self._cond:
            self._calls += 1
            if ex.outcome == "ok" and isinstance(ex.reply, msgspec.Raw):
                if ex.key == NAVIGATE:
                    self._paths.append(Point2.pairs(msgspec.json.decode(ex.reply, type=NavigateReply).path))
                elif ex.key == PUT_ON_TRAY:
                    self._tray = msgspec.json.decode(ex.reply, type=PutOnTrayReply).tray
            self._cond.notify_all()

    def take(self, calls: int, timeout: float = 5.0) -> Trace:
        """Wait until `calls` records have come (the task's step count; they trail its end), return and reset."""
        with self._cond:
            self._cond.wait_for(lambda: self._calls >= calls, timeout)
            trace = Trace(self._calls, self._paths, self._tray)
            self._calls, self._paths, self._tray = 0, [], []
        return trace

    def close(self) -> None:
        """Stop listening."""
        self._subscriber.undeclare()
