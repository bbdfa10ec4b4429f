"""The one failure type of the simulator core, carrying the RPC error code the service answers with."""

from __future__ import annotations

from shared.errors import DomainError
from shared.messages.errors import ErrorCode


class SimFailure(DomainError):
    """A refused or failed action: bad input, nothing there, out of reach, no path."""

    def __init__(self, code: ErrorCode, message: str, phase: str = "") -> None:
        super().__init__(message, code)
        self.phase = phase
        """For a failed grasp, the phase of the grasp motion that failed (its message names it too)."""

    def __str__(self) -> str:
        return f"{self.code}: {self.message}"
