"""The logs' timeline as a service other than the simulator learns it: the `clock_ns` of the simulator's latest
world state (srs/v1/sim/world), so that what it shows lies on the same timeline as the simulator's channels."""

from __future__ import annotations

import time

import msgspec
import zenoh

from shared.keys import WORLD_TOPIC, topic_key
from shared.messages.sim import SimState

ANY_SIM = topic_key("sim", f"**/{WORLD_TOPIC}")
"""The world state of every simulator: sim, and a fleet's sim/<robot>."""


class SimClock:
    """Follows the simulator's clock; `now_ns()` is its latest reading, or wall time before the first."""

    def __init__(self, session: zenoh.Session, key: str = topic_key("sim", WORLD_TOPIC)) -> None:
        self._latest = 0
        self._decode = msgspec.json.Decoder(SimState).decode
        self._sub = session.declare_subscriber(key, self._on_state)

    def _on_state(self, sample: zenoh.Sample) -> None:
        try:
            self._latest = max(self._latest, self._decode(sample.payload.to_bytes()).clock_ns)
        except msgspec.DecodeError:
            pass

    def now_ns(self) -> int:
        """The simulator's latest clock reading (ns on the logs' timeline), or wall time if none came yet."""
        return self._latest or time.time_ns()

    def close(self) -> None:
        self._sub.undeclare()
