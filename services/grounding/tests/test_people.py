"""People as adaptive fuzzy constraints (thesis §7.2.1): a person is an obstacle grown along their velocity
with the time until the robot arrives; nobody around leaves the thesis's answer unchanged."""

from __future__ import annotations

import math

import msgspec
import shapely

from services.grounding.answers import answer_grasp
from services.grounding.people import CLEARANCE, person_capsules
from shared.geometry import Box, Point3D, Pose2D
from shared.messages.grounding import GraspReply, GraspRequest, Person

OBJ = Point3D(-2.2, 0.25, 0.95)
TABLE = Box("table", -2.65, 0.25, 90.0, 1.5, 1.0, 0.85)
PLAIN = GraspRequest(robot=Pose2D(0, 0, 0), object=OBJ, furniture=[TABLE], profile="sim")


def region(reply: GraspReply) -> shapely.Geometry:
    return shapely.MultiPolygon([shapely.Polygon(p[0], p[1:]) for p in reply.region.coordinates()])


def test_nobody_around_changes_nothing() -> None:
    assert answer_grasp(msgspec.structs.replace(PLAIN, people=[], arrive_s=12.0)) == answer_grasp(PLAIN)


def test_a_person_standing_at_the_optimum_pushes_it_away() -> None:
    plain = answer_grasp(PLAIN)
    person = Person(plain.pose.x, plain.pose.y, name="Anna")
    reply = answer_grasp(msgspec.structs.replace(PLAIN, people=[person]))
    assert math.hypot(reply.pose.x - person.x, reply.pose.y - person.y) > person.r + CLEARANCE
    assert not region(reply).intersects(shapely.Point(person.x, person.y).buffer(person.r + CLEARANCE - 1e-6))
    assert "Anna" in reply.bounded_by


def test_the_constraint_grows_along_the_velocity_with_the_time_to_arrive() -> None:
    plain = answer_grasp(PLAIN)
    start = (plain.pose.x, plain.pose.y - 1.5)  # 1.5 m south of p*, walking north at 0.5 m/s
    walker = Person(*start, vx=0.0, vy=0.5, name="Ben")
    soon = answer_grasp(msgspec.structs.replace(PLAIN, people=[walker], arrive_s=0.0))
    later = answer_grasp(msgspec.structs.replace(PLAIN, people=[walker], arrive_s=4.0))
    assert math.hypot(soon.pose.x - plain.pose.x, soon.pose.y - plain.pose.y) < 0.05, "1.5 m away now: no matter"
    assert region(later).distance(shapely.Point(plain.pose.x, plain.pose.y)) > 0, "where Ben will be when the robot is"
    (capsule,) = person_capsules([walker], 4.0)
    assert capsule.b == (start[0], start[1] + 2.0) and capsule.r == walker.r + CLEARANCE
    (capped,) = person_capsules([walker], 60.0)
    assert capped.b[1] - start[1] == 5.0, "predicted 10 s ahead at most"
