"""Input checks shared by both grounding blocks: finite numbers and obstacles of real size."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import msgspec

from services.grounding.errors import BadScene
from shared.geometry import Box, Cylinder, Wall


def _first_non_finite(value: object, path: str) -> str | None:
    """Path of the first NaN or infinite number inside a builtins tree, or None."""
    if isinstance(value, float):
        return None if math.isfinite(value) else path
    items: Iterable[tuple[object, object]]
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, list | tuple):
        items = enumerate(value)
    else:
        return None
    for key, item in items:
        found = _first_non_finite(item, f"{path}.{key}" if path else str(key))
        if found is not None:
            return found
    return None


def check_finite(message: msgspec.Struct) -> None:
    """BadScene naming the first field that holds NaN or an infinity."""
    found = _first_non_finite(msgspec.to_builtins(message), "")
    if found is not None:
        raise BadScene(f"{found} is not a finite number")


def check_obstacles(furniture: Sequence[Box], cylinders: Sequence[Cylinder], walls: Sequence[Wall]) -> None:
    """BadScene for furniture or cylinders of zero or negative size and walls of zero length."""
    for box in furniture:
        if box.l <= 0 or box.w <= 0 or box.h <= 0:
            raise BadScene(f"furniture {box.name!r} has size l={box.l:g} w={box.w:g} h={box.h:g}; all must be positive")
    for i, cyl in enumerate(cylinders):
        if cyl.r <= 0:
            raise BadScene(f"cylinder {i} has radius {cyl.r:g}; it must be positive")
    for i, wall in enumerate(walls):
        if tuple(wall.a) == tuple(wall.b):
            raise BadScene(f"wall {i} has zero length")


def check_errors(e_nav: float, e_obj: float) -> float:
    """e = e_nav + e_obj; BadScene if either is negative."""
    if e_nav < 0 or e_obj < 0:
        raise BadScene(f"e_nav = {e_nav:g} and e_obj = {e_obj:g} must not be negative")
    return e_nav + e_obj
