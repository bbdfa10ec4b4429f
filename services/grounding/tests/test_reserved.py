"""A fleet's reserved regions and standing robots as obstacles: a robot grounding where another is heading (or
stands) grounds elsewhere, its region keeping the margin from the other's region (or base centre); a bad outline
or margin is refused by name; what a reserved region blocks is its own shape grown by the margin."""

from __future__ import annotations

import msgspec
import numpy as np
import pytest
import shapely

from services.grounding.answers import answer_grasp
from services.grounding.errors import BadScene
from services.grounding.obstacles import Obstacles
from services.grounding.reserved import reserved_patches
from shared.fleet_margin import margin
from shared.geometry import Box, Outline, Point2, Point3D, Pose2D
from shared.messages.grounding import GraspRequest, Reserved, Standing
from shared.outlines import BadOutline, outlines_region
from shared.profile import load_profile

OBJ = Point3D(-2.2, 0.25, 0.95)
TABLE = Box("table", -2.65, 0.25, 90.0, 1.5, 1.0, 0.85)
PLAIN = GraspRequest(robot=Pose2D(0, 0, 0), object=OBJ, furniture=[TABLE], profile="sim")
MARGIN = margin(load_profile("sim"), load_profile("sim"))


def test_a_region_another_robot_heads_for_is_kept_clear_of() -> None:
    theirs = answer_grasp(PLAIN).region.outlines()
    mine = answer_grasp(msgspec.structs.replace(PLAIN, reserved=[Reserved("r2", theirs, MARGIN)]))
    assert outlines_region(mine.region.outlines()).distance(outlines_region(theirs)) >= MARGIN
    assert "reserved by r2" in mine.bounded_by


def test_a_reserved_outline_that_is_no_polygon_is_refused_naming_the_robot() -> None:
    with pytest.raises(BadOutline, match="r2"):
        answer_grasp(msgspec.structs.replace(PLAIN, reserved=[Reserved("r2", [Outline([Point2(0, 0), Point2(1, 1)])], MARGIN)]))
    with pytest.raises(BadScene, match="margin"):
        answer_grasp(msgspec.structs.replace(PLAIN, reserved=[Reserved("r2", answer_grasp(PLAIN).region.outlines(), -0.1)]))


def test_a_robot_standing_in_the_region_is_kept_clear_of() -> None:
    alone = outlines_region(answer_grasp(PLAIN).region.outlines())  # nobody there: the region r1 would ground
    there = alone.point_on_surface()  # r2 stands where r1 would have stood
    mine = answer_grasp(msgspec.structs.replace(PLAIN, standing=[Standing("r2", there.x, there.y, MARGIN)]))
    assert outlines_region(mine.region.outlines()).distance(there) >= MARGIN - 0.02  # the disc's outline is a polygon
    assert "robot r2" in mine.bounded_by
    with pytest.raises(BadScene, match="margin"):
        answer_grasp(msgspec.structs.replace(PLAIN, standing=[Standing("r2", there.x, there.y, -0.1)]))


def test_the_area_a_reserved_region_blocks_is_its_own_shape_grown_by_the_margin() -> None:
    """A band round an object, as grounded regions are (not convex): the obstacles it becomes block exactly the band
    grown by the margin (within the arcs' polygon steps), not the box round it, and a base centre's clearance to
    them is its distance to the band less the margin."""
    band = shapely.Point(0, 0).buffer(1.0).difference(shapely.Point(0, 0).buffer(0.6)).intersection(shapely.box(0, -2, 2, 2))
    outlines = [Outline(Point2.of(band.exterior.coords[:-1]))]
    patches = reserved_patches([Reserved("r2", outlines, 0.5)])
    obstacles = Obstacles([], moving=patches)
    blocked = obstacles.grown(np.arange(len(obstacles)), 0.0, (-5, -5, 5, 5))
    grown = band.buffer(0.5, quad_segs=64)
    assert blocked.buffer(1e-6).covers(grown) and blocked.area - grown.area < 0.005 * grown.area
    assert {p.name for p in patches} == {"reserved by r2"}
    rng = np.random.default_rng(0)
    xs, ys = rng.uniform(-2, 2, 400), rng.uniform(-2, 2, 400)
    exact = np.maximum(shapely.distance(band, shapely.points(xs, ys)) - 0.5, 0.0)
    assert np.allclose(obstacles.clearances(xs, ys, np.arange(len(obstacles))), exact, atol=1e-9)
    hollow = shapely.Point(0.05, 0.0)  # about 0.55 m from the band (its inner arc): free, though in the box round it grown
    assert 0.04 < obstacles.clearance(hollow.x, hollow.y) == pytest.approx(band.distance(hollow) - 0.5, abs=1e-9)
    assert shapely.minimum_rotated_rectangle(band.buffer(0.5)).contains(hollow)
