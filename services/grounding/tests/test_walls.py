"""Walls enclose free space: the base pose and region stay on the robot's side, seeing the object."""

from __future__ import annotations

import math

import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from services.grounding.answers import answer_grasp
from services.grounding.errors import NoCollisionFreePose
from services.grounding.walls import faces
from shared.geometry import Box, Point3D, Pose2D, Wall
from shared.messages.grounding import GraspReply, GraspRequest

ROOM = [Wall((-3.0, 0.0), (3.0, 0.0)), Wall((3.0, 0.0), (3.0, 4.0)), Wall((3.0, 4.0), (-3.0, 4.0)), Wall((-3.0, 4.0), (-3.0, 0.0))]
CONSOLE = Box("Console", 0.0, 0.9, 0.0, 1.2, 1.4, 0.8)
OBJECT = Point3D(0.0, 0.3, 0.95)  # 0.3 m from the wall y = 0 and 0.1 m from the console's edge: the ring
# (0.76-0.84) crosses the wall, and its freest part lies beyond it


def _region(reply: GraspReply) -> shapely.MultiPolygon:
    return shapely.MultiPolygon([shapely.Polygon(p[0], p[1:]) for p in reply.region.coordinates()])


def _below(reply: GraspReply) -> float:
    """Area of the region on the far side of y = 0."""
    return _region(reply).intersection(shapely.box(-10, -10, 10, 0)).area


def test_the_thin_wall_alone_would_let_the_region_cross() -> None:
    """Without the walls the region lies below y = 0: the scene tests what it means to."""
    reply = answer_grasp(GraspRequest(robot=Pose2D(0.0, -2.0, 0.0), object=OBJECT, furniture=[CONSOLE]))
    assert _below(reply) > 0 and reply.pose.y < 0


@pytest.mark.parametrize("robot", [Pose2D(0.0, 3.0, 0.0), Pose2D(2.5, 0.5, 0.0), Pose2D(0.0, -2.0, 0.0)])
def test_pose_and_region_stay_inside_the_room(robot: Pose2D) -> None:
    """Inside the room, or outside every face (then the object's side counts)."""
    reply = answer_grasp(GraspRequest(robot=robot, object=OBJECT, furniture=[CONSOLE], walls=ROOM))
    assert reply.pose.y > 0 and _below(reply) == 0.0
    assert reply.c > 0 and not _region(reply).is_empty


def test_a_wall_with_a_doorway_still_hides_its_far_side() -> None:
    """The wall y = 0 has a doorway at x in [2, 3]: no closed outline, but the object sees nothing below the wall."""
    walls = [Wall((-3.0, 0.0), (2.0, 0.0)), *ROOM[1:]]
    reply = answer_grasp(GraspRequest(robot=Pose2D(0.0, -1.5, 0.0), object=OBJECT, furniture=[CONSOLE], walls=walls))
    assert reply.pose.y > 0 and _below(reply) == 0.0
    assert "wall0" in reply.bounded_by


def test_a_robot_in_another_closed_room_gets_a_clear_error() -> None:
    """Two closed rooms split by the wall y = 0: the object's room is not the robot's."""
    walls = [*ROOM, Wall((-3.0, 0.0), (-3.0, -3.0)), Wall((-3.0, -3.0), (3.0, -3.0)), Wall((3.0, -3.0), (3.0, 0.0))]
    req = GraspRequest(robot=Pose2D(0.0, -2.0, 0.0), object=OBJECT, furniture=[CONSOLE], walls=walls)
    with pytest.raises(NoCollisionFreePose, match="robot's side of the walls"):
        answer_grasp(req)


def test_walls_meeting_mid_segment_close_outlines() -> None:
    """A T-junction: the partition y = 2 ends in the middle of the side walls, yet closes two faces."""
    segments = tuple((w.a, w.b) for w in ROOM) + (((-3.0, 2.0), (3.0, 2.0)),)
    assert sorted(round(f.area, 9) for f in faces(segments)) == [12.0, 12.0]


@st.composite
def walled_scenes(draw) -> GraspRequest:
    """A rotated rectangular room, the object on a console against one of its walls, the robot inside."""
    w, h, phi = draw(st.floats(2.5, 6.0)), draw(st.floats(2.5, 6.0)), draw(st.floats(-180, 180))
    c, s = math.cos(math.radians(phi)), math.sin(math.radians(phi))

    def tf(x: float, y: float) -> tuple[float, float]:
        return c * x - s * y, s * x + c * y

    corners = [tf(0, 0), tf(w, 0), tf(w, h), tf(0, h)]
    walls = [Wall(corners[k], corners[(k + 1) % 4]) for k in range(4)]
    u, gap = draw(st.floats(0.5, w - 0.5)), draw(st.floats(0.05, 0.7))
    console = Box("Console", *tf(u, gap / 2 + 0.2), phi, 0.8, 0.4, 0.8)
    obj = Point3D(*tf(u, gap / 2 + 0.2), draw(st.sampled_from([0.8, 0.95])))
    robot = Pose2D(*tf(draw(st.floats(0.3, w - 0.3)), draw(st.floats(0.3, h - 0.3))), 0.0)
    return GraspRequest(robot=robot, object=obj, furniture=[console], walls=walls)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(walled_scenes())
def test_the_region_never_crosses_a_closed_wall_outline(req: GraspRequest) -> None:
    try:
        reply = answer_grasp(req)
    except NoCollisionFreePose:
        assume(False)
        raise
    room = shapely.Polygon([w.a for w in req.walls])
    region = _region(reply)
    assert region.difference(room).area < 1e-12
    assert all(region.intersection(shapely.LineString([w.a, w.b])).length == 0 for w in req.walls)
    assert room.covers(shapely.Point(reply.pose.x, reply.pose.y))
