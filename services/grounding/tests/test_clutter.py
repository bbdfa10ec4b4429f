"""Clutter on the object's surface closes grasp types by bearing; the region is built from the open ones, and
with no clutter it is the thesis's construction exactly (docs/clutter.md)."""

from __future__ import annotations

import math

import msgspec
import numpy as np
import pytest
import shapely

from services.grounding.answers import answer_grasp
from services.grounding.clutter import (
    BEARING_STEP_DEG,
    FAILED_HALF_WIDTH_DEG,
    SQUARE_TOL_DEG,
    TOP_SQUARE_TOL_DEG,
    FailedFrom,
    Openings,
    openings,
)
from services.grounding.errors import NoCollisionFreePose
from services.grounding.grasp import ground_grasp
from services.grounding.obstacles import Obstacles
from shared.geometry import Box, Point3D, Pose2D
from shared.messages.grounding import GraspRequest
from shared.profile import load_profile

OBJ = Point3D(-2.2, 0.25, 0.95)
TABLE = Box("table", -2.65, 0.25, 90.0, 1.5, 1.0, 0.85)


def scene(*clutter: Box, profile: str = "sim") -> GraspRequest:
    """The thesis 4.2.4 table with the object near its +x edge, the robot at the origin."""
    return GraspRequest(robot=Pose2D(0, 0, 0), object=OBJ, furniture=[TABLE], clutter=list(clutter), profile=profile)


def milk(name: str, dx: float, dy: float, h: float = 0.2) -> Box:
    """A milk-box-sized object at an offset from the target, standing on the table."""
    return Box(name, OBJ.x + dx, OBJ.y + dy, 0.0, 0.07, 0.07, TABLE.h + h)


def at(bearing_deg: float) -> int:
    """Index of a bearing in Openings.bearings."""
    return int(round(bearing_deg / BEARING_STEP_DEG)) % int(360 / BEARING_STEP_DEG)


def open_at(gaps: Openings, bearing_deg: float) -> bool:
    """Whether some type is open at a bearing, the sectors' edges (half a step either side) counting as open."""
    half = BEARING_STEP_DEG / 2
    return bool(gaps.any_open[at(bearing_deg - half + 1e-6)] or gaps.any_open[at(bearing_deg + half - 1e-6)])


def test_no_clutter_is_the_thesis_construction() -> None:
    plain = GraspRequest(robot=Pose2D(0, 0, 0), object=OBJ, furniture=[TABLE], profile="sim")
    assert answer_grasp(plain) == answer_grasp(scene())
    assert answer_grasp(scene()).open_types == ["front", "top", "left", "right"]


def test_a_box_beside_the_object_closes_the_approaches_that_pass_it() -> None:
    gaps = openings(OBJ, [milk("Bottle1", 0.15, 0.0)])
    assert not gaps.open["front"][at(0)] and gaps.open["front"][at(180)] and gaps.open["front"][at(90)]
    assert not gaps.open["left"][at(90)] and not gaps.open["right"][at(-90)]
    assert gaps.open["top"][at(0)] and gaps.open["top"][at(180)], "15 cm away it leaves the top grasp's fingers room"
    assert not gaps.open["top"][at(40)] and not gaps.open["top"][at(-40)], "the open fingers sweep down past it on the way"
    low = openings(OBJ, [milk("Book1", 0.15, 0.0, h=0.04)])
    assert low.open["front"].all() and low.open["top"].all(), "a side approach passes over a flat book, the fingers too"
    short = openings(OBJ, [milk("Medicine1", 0.15, 0.0, h=0.12)])
    assert short.open["top"].all() and not short.open["front"][at(0)], "a box lower than the finger tips stops only side grasps"


def test_a_grasp_is_open_only_near_square_to_the_target() -> None:
    """Side grasps within SQUARE_TOL_DEG of square to a face; the top grasp, whose fingers close across the bearing,
    within TOP_SQUARE_TOL_DEG (before, it was open all round, and far off square the box was dropped)."""
    gaps = openings(OBJ, [], target_yaw=30.0)
    for t, tol in (("front", SQUARE_TOL_DEG), ("left", SQUARE_TOL_DEG), ("right", SQUARE_TOL_DEG), ("top", TOP_SQUARE_TOL_DEG)):
        assert [int(b) for b in gaps.bearings[gaps.open[t]]] == [b for b in range(0, 360, 2) if abs((b - 30 + 45) % 90 - 45) <= tol]
    assert not gaps.open["top"][at(75)] and gaps.open["top"][at(50)]
    assert openings(OBJ, []).open["top"].all(), "with the target's yaw unknown nothing closes it"


def test_the_base_stands_only_where_the_chosen_grasp_type_is_open() -> None:
    cups = [milk(f"Cup{k}", 0.1 * math.cos(math.radians(a)), 0.1 * math.sin(math.radians(a)), h=0.25) for k, a in enumerate((330, 0, 30))]
    gaps = openings(OBJ, cups)
    assert gaps.types == ["front", "top"] and 0 < gaps.any_open.sum() < len(gaps.bearings) / 2
    reply, plain = answer_grasp(scene(*cups)), answer_grasp(scene())
    (chosen,) = reply.open_types
    assert chosen in gaps.types
    one = Openings(gaps.bearings, {t: gaps.open[chosen] for t in gaps.open})
    assert open_at(one, math.degrees(math.atan2(reply.pose.y - OBJ.y, reply.pose.x - OBJ.x)) % 360)
    region = shapely.MultiPolygon([shapely.Polygon(p[0], p[1:]) for p in reply.region.coordinates()])
    pts = np.array([pt for p in reply.region.coordinates() for pt in p[0]])
    bearings = np.degrees(np.arctan2(pts[:, 1] - OBJ.y, pts[:, 0] - OBJ.x)) % 360
    assert region.area > 0 and all(open_at(one, b) for b in bearings)
    layer = load_profile("sim").layer_at(OBJ.z)
    ring = layer.for_types([chosen])
    assert (ring.r_c, ring.support) != (layer.r_c, layer.support), "the chosen type's own ring, not the HDZ-g's"
    assert ring.r_c - ring.support < reply.band[0] < reply.band[1] < ring.r_c + ring.support
    assert reply.band != plain.band


def test_the_type_best_placed_is_chosen_and_a_failed_one_is_left_out() -> None:
    """On an empty surface with the target's yaw known every type is open (the sides square to it); the grounding
    ranks the types by c* and a type that failed is not grounded again."""
    req = msgspec.structs.replace(scene(), object_yaw=0.0)
    first = answer_grasp(req)
    (chosen,) = first.open_types
    layer = load_profile("sim").layer_at(OBJ.z)
    again = ground_grasp(OBJ, req.robot, Obstacles([TABLE]), load_profile("sim"), 0.025, (), 0.0, (chosen,))
    assert again.open_types != [chosen] and again.open_types[0] in ("front", "top")
    for g in (first, again):
        ring = layer.for_types(list(g.open_types))
        assert ring.r_c - ring.support < math.hypot(g.pose.x - OBJ.x, g.pose.y - OBJ.y) < ring.r_c + ring.support
    with pytest.raises(NoCollisionFreePose, match="left untried"):
        ground_grasp(OBJ, req.robot, Obstacles([TABLE]), load_profile("sim"), 0.025, (), 0.0, ("front", "top", "left", "right"))


def test_clutter_that_closes_everything_is_a_clear_error() -> None:
    walls = [milk(f"Box{k}", 0.09 * math.cos(math.radians(a)), 0.09 * math.sin(math.radians(a)), h=0.3) for k, a in enumerate(range(0, 360, 20))]
    with pytest.raises(NoCollisionFreePose, match="clutter blocks every grasp type"):
        answer_grasp(scene(*walls))


def test_the_request_and_reply_carry_clutter_and_open_types() -> None:
    req = scene(milk("Bottle1", 0.15, 0.0))
    assert msgspec.json.decode(msgspec.json.encode(req), type=GraspRequest) == req


def test_a_type_that_failed_from_a_bearing_is_closed_around_it_only() -> None:
    gaps = openings(OBJ, [], failed=[FailedFrom("top", 180.0), FailedFrom("front", 0.0)])
    off = np.abs((gaps.bearings - 180.0 + 180.0) % 360.0 - 180.0)
    assert (gaps.open["top"] == (off > FAILED_HALF_WIDTH_DEG)).all()
    assert not gaps.open["front"][at(0)] and gaps.open["front"][at(180)] and gaps.open["front"][at(90)]
    assert gaps.open["left"][at(0)], "the other types stay open where they were"


def test_a_failed_grasp_sends_the_base_to_another_bearing_for_the_same_type() -> None:
    """After grasps failed from where the grounding sent the base, the next grounding does not stand there again:
    it keeps a type that is open elsewhere, on another bearing (before, a failed type was dropped everywhere, and
    once both working types had failed an empty surface's grounding sent the base back to where it had failed)."""
    profile, robot = load_profile("sim"), Pose2D(0, 0, 0)
    first = ground_grasp(OBJ, robot, Obstacles([TABLE]), profile, 0.025, (), 0.0)
    where = math.degrees(math.atan2(first.pose.y - OBJ.y, first.pose.x - OBJ.x))
    assert first.open_types == ["front"]
    failed = [FailedFrom("front", where), FailedFrom("top", where)]
    again = ground_grasp(OBJ, robot, Obstacles([TABLE]), profile, 0.025, (), 0.0, failed=failed)
    assert again.open_types in (["front"], ["top"]), "the types stay open on other bearings"
    pts = np.vstack([[[again.pose.x, again.pose.y]], shapely.get_coordinates(again.region.polygon)])
    off = np.abs((np.degrees(np.arctan2(pts[:, 1] - OBJ.y, pts[:, 0] - OBJ.x)) - where + 180.0) % 360.0 - 180.0)
    assert (off >= FAILED_HALF_WIDTH_DEG - BEARING_STEP_DEG / 2 - 1e-6).all(), "pose and region keep out of the failed wedge"


def test_without_the_sweep_a_top_grasp_opens_where_only_the_sweep_closed_it() -> None:
    """The top grasp's sweep hits at some distances of the base only; the model without it keeps every other
    closure (docs/clutter.md), so a grounding the whole model leaves no room for can be tried with less of it."""
    box = [milk("Bottle1", 0.15, 0.0)]
    whole, lenient = openings(OBJ, box), openings(OBJ, box, sweep=False)
    assert not whole.open["top"][at(40)] and lenient.open["top"][at(40)]
    assert (lenient.open["front"] == whole.open["front"]).all() and not lenient.open["front"][at(0)]
    fingers = openings(OBJ, [milk("Bottle1", 0.0, 0.1, h=0.25)], sweep=False)
    assert not fingers.open["top"][at(0)], "the fingers' own closure stays"
