"""A region's parts as outlines and back: a grounded MultiPolygon's outer rings round-trip to the same area, holes
and all parts kept apart; an outline that is no polygon (too few points, crossing itself, no area) is refused
by one error naming what it outlines and which part."""

from __future__ import annotations

import pytest
import shapely

from shared.geometry import Outline, Point2
from shared.messages.grounding import MultiPolygon, Polygon, Ring
from shared.outlines import BadOutline, outlines_region

SQUARE = [Point2(0, 0), Point2(1, 0), Point2(1, 1), Point2(0, 1)]


def _ring(points: list[Point2]) -> Ring:
    return Ring([*points, points[0]])


def test_a_regions_parts_come_back_as_the_polygons_they_outline() -> None:
    far = [Point2(p.x + 3, p.y) for p in SQUARE]
    hole = [Point2(0.4, 0.4), Point2(0.6, 0.4), Point2(0.6, 0.6), Point2(0.4, 0.6)]
    region = MultiPolygon([Polygon([_ring(SQUARE), _ring(hole)]), Polygon([_ring(far)])], type="MultiPolygon")
    outlines = region.outlines()
    assert outlines == [Outline(SQUARE), Outline(far)]  # outer rings only, first point not repeated
    back = outlines_region(outlines)
    assert back.area == pytest.approx(2.0) and len(shapely.get_parts(back)) == 2


@pytest.mark.parametrize("points", [SQUARE[:2], [Point2(0, 0), Point2(1, 1), Point2(1, 0), Point2(0, 1)],
                                    [Point2(0, 0), Point2(1, 1), Point2(2, 2)]],
                         ids=["two points", "crossing itself", "no area"])
def test_an_outline_that_is_no_polygon_is_refused_naming_it(points: list[Point2]) -> None:
    with pytest.raises(BadOutline, match=r"robot r2's region: outline 2 of 2 is no polygon") as bad:
        outlines_region([Outline(SQUARE), Outline(points)], "robot r2's region")
    assert bad.value.code == "bad_request"
