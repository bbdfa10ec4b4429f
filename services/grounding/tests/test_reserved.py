"""A fleet's reserved regions and standing robots as obstacles: a robot grounding where another is heading (or
stands) grounds elsewhere, its region keeping the margin from the other's region (or base centre); a bad outline
or margin is refused by name."""

from __future__ import annotations

import msgspec
import pytest

from services.grounding.answers import answer_grasp
from services.grounding.errors import BadScene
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
