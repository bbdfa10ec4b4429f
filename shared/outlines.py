"""Outlines (a region's parts, as messages carry them: shared.geometry.Outline) back to one shapely geometry, each
checked to be a polygon: the one rule for the KB's reservations, the grounding's reserved obstacles and the
coordinator's hand-over room."""

from __future__ import annotations

from collections.abc import Sequence

import shapely

from shared.errors import DomainError
from shared.geometry import Outline, Point2


class BadOutline(DomainError):
    """An outline that is no polygon: fewer than 3 points, crossing itself, or of no area (a bad_request)."""


def outlines_region(parts: Sequence[Outline], what: str = "a region") -> shapely.Geometry:
    """The union of the parts' polygons; BadOutline naming `what` the parts outline and the first part that has
    fewer than 3 points, is not a valid polygon or has no area."""
    polygons = []
    for i, part in enumerate(parts):
        polygon = shapely.Polygon(Point2.pairs(part.points)) if len(part.points) >= 3 else None
        if polygon is None or not polygon.is_valid or polygon.area <= 0:
            raise BadOutline(f"{what}: outline {i + 1} of {len(parts)} is no polygon: it needs 3 or more points outlining a "
                             f"valid polygon of area > 0 (it has {len(part.points)} points)")
        polygons.append(polygon)
    return shapely.unary_union(polygons)
