"""Bad input gets a typed error naming the problem; odd but valid input still grounds."""

from __future__ import annotations

import math

import pytest

from services.grounding.answers import answer_grasp, answer_reach, answer_scan
from services.grounding.errors import BadScene, NoCollisionFreePose
from shared.geometry import Box, Cylinder, Point3D, Pose2D, Wall
from shared.messages.grounding import GraspRequest, ReachRequest, ScanRequest
from shared.profile import UnreachableAltitude

TABLE = Box("Table", 0.0, 0.0, 0.0, 0.9, 0.9, 0.74)


def _grasp(**kw) -> GraspRequest:
    base = dict(robot=Pose2D(2.0, 0.0, 0.0), object=Point3D(0.3, 0.0, 0.84), furniture=[TABLE])
    return GraspRequest(**{**base, **kw})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_numbers_name_the_field(bad: float) -> None:
    with pytest.raises(BadScene, match=r"object\.x"):
        answer_grasp(_grasp(object=Point3D(bad, 0.0, 0.84)))
    with pytest.raises(BadScene, match=r"furniture\.0\.yaw"):
        answer_grasp(_grasp(furniture=[Box("T", 0, 0, bad, 1, 1, 1)]))
    with pytest.raises(BadScene, match=r"pose\.yaw"):
        answer_reach(ReachRequest(Pose2D(0, 0, bad), Point3D(1, 0, 0.9)))


@pytest.mark.parametrize("l, w, h", [(0.0, 1.0, 0.7), (1.0, -0.2, 0.7), (1.0, 1.0, 0.0)])
def test_furniture_of_no_size(l: float, w: float, h: float) -> None:
    with pytest.raises(BadScene, match="'Flat'"):
        answer_grasp(_grasp(furniture=[TABLE, Box("Flat", 3, 3, 0, l, w, h)]))


def test_degenerate_cylinders_and_walls() -> None:
    with pytest.raises(BadScene, match="cylinder 0"):
        answer_grasp(_grasp(cylinders=[Cylinder(1, 1, 0.0)]))
    with pytest.raises(BadScene, match="wall 0"):
        answer_grasp(_grasp(walls=[Wall((1.0, 1.0), (1.0, 1.0))]))


def test_unreachable_altitude_names_the_layer() -> None:
    with pytest.raises(UnreachableAltitude, match=r"'top' \[1\.1, inf\)"):
        answer_grasp(_grasp(object=Point3D(0.3, 0.0, 1.2)))
    with pytest.raises(UnreachableAltitude, match="bottom"):
        answer_reach(ReachRequest(Pose2D(0, 0, 0), Point3D(1, 0, 0.3)))


def test_no_collision_free_pose_reports_the_best_value() -> None:
    big = Box("Bed", 0.0, 0.0, 0.0, 4.0, 4.0, 0.5)
    with pytest.raises(NoCollisionFreePose, match="best constraint value 0") as err:
        answer_grasp(_grasp(furniture=[big]))
    assert err.value.code == "no_solution"


def test_error_budget_beyond_the_support_margin() -> None:
    with pytest.raises(BadScene, match="support margin"):
        answer_grasp(_grasp(e_nav=0.03, e_obj=0.01))
    with pytest.raises(BadScene, match="negative"):
        answer_grasp(_grasp(e_nav=-0.01))


def test_empty_furniture_list_is_valid() -> None:
    """The original SRS code crashed on it."""
    reply = answer_grasp(_grasp(furniture=[]))
    assert reply.c == 1.0 and reply.branch == 1 and reply.bounded_by == []
    assert math.hypot(reply.pose.x - 0.3, reply.pose.y) == pytest.approx(0.695 + 0.001, abs=1e-6)


def test_missing_object_and_unknown_workspace() -> None:
    with pytest.raises(BadScene, match="location"):
        answer_grasp(_grasp(object=None))
    with pytest.raises(BadScene, match="'Sofa'.*Table"):
        answer_scan(ScanRequest(robot=Pose2D(0, 0, 0), workspace="Sofa", furniture=[TABLE]))
