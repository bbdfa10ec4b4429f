"""Why a grounding fails, each with the RPC error code the service layer answers with."""

from __future__ import annotations


class GroundingError(ValueError):
    """Base of every grounding failure; `code` is a shared.rpc error code."""

    code = "bad_request"


class BadScene(GroundingError):
    """The input is malformed: non-finite numbers, furniture of no size, unknown names."""

    code = "bad_request"


class UnknownProfile(GroundingError):
    """No robot profile of that name ships."""

    code = "not_found"


class UnreachableAltitude(GroundingError):
    """The object's altitude lies in a layer where the FRS is empty (R = 0 everywhere)."""

    code = "unreachable"


class NoCollisionFreePose(GroundingError):
    """Every plateau location lies on an obstacle footprint (c* = 0)."""

    code = "no_solution"
