"""The thesis's reported groundings (thesis Chs. 4–6; docs/design.md §2–4), reproduced from the shipped map data."""

from __future__ import annotations

import math

import pytest
import shapely

from services.grounding.answers import answer_grasp, answer_scan
from services.grounding.scan import scan_candidates
from services.grounding.scene import scenario_scene
from shared.environment import load_environment
from shared.geometry import Box, Cylinder, Point3D, Pose2D
from shared.messages.grounding import GraspRequest, ScanRequest
from shared.profile import load_profile

# scenario, object, thesis band (inner, outer), cut: (axis, "min"/"max", value), thesis pose (x, y, yaw)
CH6 = [
    ("exp1", "MilkBox0", (0.76, 0.84), (0, "min", -2.14), (-2.11, 0.2, 0.0)),
    ("exp2", "MilkBox0", (0.66, 0.73), (1, "max", 0.09), (0.65, 0.08, -90.0)),
    ("exp3", "Medicine0", (0.76, 0.84), (0, "max", 7.64), (7.64, 2.5, 180.0)),
]


def _region(reply):
    return shapely.MultiPolygon([shapely.Polygon(p[0], p[1:]) for p in reply.region.coordinates()])


@pytest.mark.parametrize("scenario, obj, band, cut, pose", CH6)
def test_ch6_regions(scenario: str, obj: str, band: tuple[float, float], cut: tuple, pose: tuple) -> None:
    reply = answer_grasp(scenario_scene(scenario, obj))
    assert reply.c == pytest.approx(1.0, abs=1e-9)
    assert pytest.approx(0.71, abs=0.005) == reply.RL
    assert reply.branch == 1
    assert reply.band[0] == pytest.approx(band[0], abs=0.015)
    assert reply.band[1] == pytest.approx(band[1], abs=0.015)
    axis, side, value = cut
    bounds = _region(reply).bounds
    edge = bounds[axis] if side == "min" else bounds[axis + 2]
    assert edge == pytest.approx(value, abs=0.015)
    assert math.hypot(reply.pose.x - pose[0], reply.pose.y - pose[1]) < 0.06
    assert abs((reply.pose.yaw - pose[2] + 180) % 360 - 180) < 6.0


def test_ch4_simulation_1_unconstrained_pose() -> None:
    """Thesis 4.1.4: estimated object (-2.2, 0.25), robot at the origin, no obstacles -> (-1.41, 0.16, -6.48°)."""
    reply = answer_grasp(GraspRequest(robot=Pose2D(0, 0, 0), object=Point3D(-2.2, 0.25, 0.95)))
    assert math.hypot(reply.pose.x + 1.41, reply.pose.y - 0.16) < 0.02
    assert reply.pose.yaw == pytest.approx(-6.48, abs=0.5)
    assert reply.c == 1.0 and reply.bounded_by == []


def _env_scan(env_name: str, workspace: str) -> tuple:
    env = load_environment(env_name)
    req = ScanRequest(robot=Pose2D(0, 0, 0), workspace=workspace, furniture=[f.box() for f in env.furniture], walls=env.walls)
    return env, answer_scan(req)


def _as_set(poses, digits: int = 9) -> set[tuple[float, float, float]]:
    return {(round(p.x, digits), round(p.y, digits), round(p.yaw, digits)) for p in poses}


def test_scan_candidates_dishwasher() -> None:
    env = load_environment("ipa-kitchen")
    got = _as_set(scan_candidates(env.piece("Dishwasher0").box(), load_profile("cob3")))
    assert got == {(-2.3, 0.159, 0.0), (-3.2, -0.741, -90.0), (-4.1, 0.159, 180.0), (-3.2, 1.059, 90.0)}


def test_scan_candidates_table_match_thesis_to_its_rounding() -> None:
    thesis = [(1.7, 1.44, 0), (1.7, 0.99, 0), (0.43, 0.16, -90), (0.88, 0.16, -90),
              (-0.4, 1.44, 180), (-0.4, 0.99, 180), (0.43, 2.26, 90), (0.88, 2.26, 90)]
    env = load_environment("ipa-kitchen")
    got = scan_candidates(env.piece("Table0").box(), load_profile("cob3"))
    assert len(got) == 8
    for x, y, yaw in thesis:
        assert any(abs(p.x - x) <= 0.005 + 1e-9 and abs(p.y - y) <= 0.005 + 1e-9 and p.yaw == yaw for p in got)


def test_scan_candidates_shelf() -> None:
    env = load_environment("milan-home")
    got = _as_set(scan_candidates(env.piece("IkeaShelfMilan").box(), load_profile("cob3")))
    thesis = {(9.4, 3.0, 0.0), (9.4, 2.5, 0.0), (9.4, 2.0, 0.0), (8.6, 1.15, -90.0),
              (7.8, 3.0, 180.0), (7.8, 2.5, 180.0), (7.8, 2.0, 180.0), (8.6, 3.85, 90.0)}
    assert got == thesis


def test_scan_filter_dishwasher_keeps_the_thesis_pose() -> None:
    _, reply = _env_scan("ipa-kitchen", "Dishwasher0")
    assert _as_set(reply.poses) == {(-2.3, 0.159, 0.0)}
    reasons = {(round(r.x, 3), round(r.y, 3)): r.reason for r in reply.rejected}
    assert "Stove0" in reasons[(-3.2, -0.741)]
    assert "Sink0" in reasons[(-3.2, 1.059)]
    assert reasons[(-4.1, 0.159)] == "outside the map"


def test_scan_filter_table_nearest_first() -> None:
    _, reply = _env_scan("ipa-kitchen", "Table0")
    first = reply.poses[0]
    assert (round(first.x, 3), round(first.y, 3), first.yaw) == (0.425, 0.16, -90.0)
    kept = _as_set(reply.poses, 3)
    assert (0.875, 0.16, -90.0) in kept
    assert all("Sofa0" in r.reason for r in reply.rejected if r.x > 1.6)
    dist = [math.hypot(p.x, p.y) for p in reply.poses]
    assert dist == sorted(dist)


def test_scan_filter_shelf_drops_the_wall_side() -> None:
    _, reply = _env_scan("milan-home", "IkeaShelfMilan")
    kept = _as_set(reply.poses, 3)
    assert {(7.8, 2.0, 180.0), (7.8, 2.5, 180.0), (7.8, 3.0, 180.0)} <= kept
    assert all(abs(r.x - 9.4) < 1e-9 and r.reason.startswith("meets wall") for r in reply.rejected)


def _ch4_constrained(table_yaw: float) -> tuple[float, float, float]:
    """Thesis 4.2.4: the table at (-2.65, 0.25), 1.5 x 1.0, with `table_yaw`; a cylinder of radius 0.1 at
    (-1.75, 0.0); the object estimated at (-2.2, 0.25); the robot at the origin. p* as (x, y, yaw)."""
    table = Box("table", -2.65, 0.25, table_yaw, 1.5, 1.0, 0.9)
    reply = answer_grasp(GraspRequest(robot=Pose2D(0, 0, 0), object=Point3D(-2.2, 0.25, 0.95), furniture=[table], cylinders=[Cylinder(-1.75, 0.0, 0.1)]))
    return reply.pose.x, reply.pose.y, reply.pose.yaw


def test_ch4_constrained_simulation_with_the_long_side_along_y() -> None:
    """Thesis 4.2.4 gives p* = (-1.51, 0.65, 30.01°). Its table's 1.5 m side runs along the world y axis (the
    thesis's own convention at yaw 0: its Milan shelf and its scan poses read the same way); with it we land
    within 6 cm, and with the long side along x we do not."""
    x, y, yaw = _ch4_constrained(90.0)
    assert math.hypot(x + 1.51, y - 0.65) < 0.06
    assert abs(yaw - 30.01) < 4.0
    x, y, _ = _ch4_constrained(0.0)
    assert math.hypot(x + 1.51, y - 0.65) > 0.15
