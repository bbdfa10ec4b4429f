"""The one failure type of the simulator core, carrying the RPC error code the service answers with."""

from __future__ import annotations


class SimFailure(ValueError):
    """A refused or failed action: bad input, nothing there, out of reach, no path."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message
