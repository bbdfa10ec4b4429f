"""Why a grounding fails, each with the RPC error code the service layer answers with (shared.errors)."""

from __future__ import annotations

from shared.errors import DomainError
from shared.messages.errors import ErrorCode


class GroundingError(DomainError):
    """Base of every grounding failure (robot profile failures are shared.profile's)."""

    code: ErrorCode = "bad_request"


class BadScene(GroundingError):
    """The input is malformed: non-finite numbers, furniture of no size, unknown names."""

    code: ErrorCode = "bad_request"


class NoCollisionFreePose(GroundingError):
    """Every plateau location lies on an obstacle footprint (c* = 0)."""

    code: ErrorCode = "no_solution"
