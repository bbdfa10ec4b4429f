"""Properties of the grasp grounding over random scenes (hypothesis): Theorem 5.1's guarantees and invariance."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from services.grounding.answers import answer_grasp
from services.grounding.cutsets import CutSets
from services.grounding.errors import NoCollisionFreePose
from services.grounding.frs import closeness, reachability
from services.grounding.obstacles import Obstacles
from services.grounding.optimum import TIE, DepthSets
from shared.geometry import Box, Cylinder, Point3D, Pose2D
from shared.messages.grounding import GraspReply, GraspRequest
from shared.profile import load_profile

COB3 = load_profile("cob3")
POLYGON_TOL = 5e-3  # R*'s polygon lies inside the true set; thin wedges at p* may be lost (seen: 3.8 mm)
DEPTH_TOL = 2e-3  # t* comes from polygons good to ~1.4 mm, and that error is not the same once the scene is rotated
SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def scenes(draw) -> GraspRequest:
    """A table holding the object somewhere on its top, a few other boxes and cylinders around, a robot."""
    unit = st.floats(-1.0, 1.0)
    tx, ty = draw(st.floats(-3, 3)), draw(st.floats(-3, 3))
    tl, tw, tyaw = draw(st.floats(0.4, 1.6)), draw(st.floats(0.4, 1.2)), draw(st.floats(-180, 180))
    table = Box("Table", tx, ty, tyaw, tl, tw, 0.74)
    u, v = draw(unit) * tl * 0.45, draw(unit) * tw * 0.45
    c, s = math.cos(math.radians(tyaw)), math.sin(math.radians(tyaw))
    ox, oy = tx + c * u - s * v, ty + s * u + c * v
    z = draw(st.sampled_from([0.8, 0.95]))
    boxes = [
        Box(f"B{i}", ox + draw(unit) * 2, oy + draw(unit) * 2, draw(st.floats(-180, 180)),
            draw(st.floats(0.2, 1.0)), draw(st.floats(0.2, 1.0)), 0.8)
        for i in range(draw(st.integers(0, 3)))
    ]
    cylinders = [
        Cylinder(ox + draw(unit) * 1.5, oy + draw(unit) * 1.5, draw(st.floats(0.05, 0.3)))
        for _ in range(draw(st.integers(0, 2)))
    ]
    robot = Pose2D(ox + draw(unit) * 4, oy + draw(unit) * 4, draw(st.floats(-180, 180)))
    return GraspRequest(robot=robot, object=Point3D(ox, oy, z), furniture=[table, *boxes], cylinders=cylinders)


def _ground(req: GraspRequest) -> GraspReply:
    try:
        return answer_grasp(req)
    except NoCollisionFreePose:
        assume(False)
        raise


def _polygon(reply: GraspReply) -> shapely.MultiPolygon:
    return shapely.MultiPolygon([shapely.Polygon(p[0], p[1:]) for p in reply.region.coordinates()])


def _constraint(req: GraspRequest, x: float, y: float, d_max: float) -> float:
    """C~ computed afresh from the request's shapes."""
    p = shapely.Point(x, y)
    gaps = [shapely.Polygon(b.corners()).distance(p) for b in req.furniture]
    gaps += [max(0.0, math.hypot(x - c.x, y - c.y) - c.r) for c in req.cylinders]
    return min(1.0, min(gaps) / d_max)


def _samples(region: shapely.MultiPolygon) -> list[tuple[float, float]]:
    """Vertices of the region plus a grid of its interior points."""
    pts = [tuple(xy) for xy in shapely.get_coordinates(region)]
    x0, y0, x1, y1 = region.bounds
    grid = [(x, y) for x in np.linspace(x0, x1, 25) for y in np.linspace(y0, y1, 25)]
    return pts + [q for q in grid if region.contains(shapely.Point(q))]


@SETTINGS
@given(scenes())
def test_theorem_5_1_guarantees(req: GraspRequest) -> None:
    reply = _ground(req)
    layer = COB3.layer_at(req.object.z)
    ox, oy = req.object.x, req.object.y
    p = reply.pose
    region = _polygon(reply)
    assert reachability(p.x, p.y, p.yaw, ox, oy, layer, COB3) == pytest.approx(1.0, abs=1e-9), "R(p*) = 1"
    assert _constraint(req, p.x, p.y, layer.r_in) == pytest.approx(reply.c, abs=1e-12), "C~(p*) = c"
    assert reply.c <= reply.c_star + 1e-9
    level = reply.RL if reply.branch == 1 else reply.RL ** (1 / reply.alpha)
    assert reply.band[0] <= math.hypot(p.x - ox, p.y - oy) <= reply.band[1], "p* lies in R* (its band ...)"
    assert region.distance(shapely.Point(p.x, p.y)) < POLYGON_TOL, "... and near its polygon, which lies inside"
    for x, y in _samples(region):
        assert _constraint(req, x, y, layer.r_in) >= reply.c - 1e-9, "R* ⊆ C_c"
        assert closeness(math.hypot(x - ox, y - oy), layer) >= level - 1e-9, "R* inside the objective's cut"


@SETTINGS
@given(scenes())
def test_branch_2_regions_lie_inside_the_branch_1_band(req: GraspRequest) -> None:
    reply = _ground(req)
    layer = COB3.layer_at(req.object.z)
    assert (reply.branch == 2) == (reply.c < reply.RL)
    branch_1_half = layer.support - (req.e_nav + req.e_obj)
    if reply.branch == 2:
        assert reply.alpha > 1
        assert layer.r_c - branch_1_half < reply.band[0] <= reply.band[1] < layer.r_c + branch_1_half
    else:
        assert reply.band == pytest.approx((layer.r_c - branch_1_half, layer.r_c + branch_1_half))


def _moved(req: GraspRequest, dx: float, dy: float, phi: float) -> GraspRequest:
    c, s = math.cos(math.radians(phi)), math.sin(math.radians(phi))

    def tf(x: float, y: float) -> tuple[float, float]:
        return c * x - s * y + dx, s * x + c * y + dy

    o, r = req.object, req.robot
    return GraspRequest(
        robot=Pose2D(*tf(r.x, r.y), r.yaw + phi),
        object=Point3D(*tf(o.x, o.y), o.z),
        furniture=[Box(b.name, *tf(b.x, b.y), b.yaw + phi, b.l, b.w, b.h) for b in req.furniture],
        cylinders=[Cylinder(*tf(cy.x, cy.y), cy.r) for cy in req.cylinders],
    ), tf


def _depth_sets(req: GraspRequest) -> DepthSets:
    assert req.object is not None
    layer = COB3.layer_at(req.object.z)
    return DepthSets(CutSets(req.object.x, req.object.y, layer, Obstacles(req.furniture, req.cylinders, req.walls), (req.robot.x, req.robot.y)))


def _depth(sets: DepthSets, x: float, y: float) -> float:
    """The depth t of a location (optimum.py: the largest t with it in S(t)), by bisection on the exact membership."""
    lo, hi = 0.0, sets.d_max + sets.layer.plateau
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sets.members(np.array([x]), np.array([y]), mid)[0] else (lo, mid)
    return lo


NEAR_TIE = GraspRequest(  # two optima 0.3 m apart as seen from the robot, the nearer one 0.1 mm under the tie level
    robot=Pose2D(3.6958099014946466, -0.14314180174680724, 0.0), object=Point3D(-0.3041900985053534, -0.14314180174680724, 0.8),
    furniture=[Box("Table", 0.0, 0.0, 115.5, 0.400390625, 0.9375, 0.74), Box("B0", -0.3041900985053534, -0.14314180174680724, 86.75, 0.38671875, 1.0, 0.8)],
    cylinders=[Cylinder(-0.3041900985053534, -0.14314180174680724, 0.125)])


@settings(max_examples=15, deadline=None)
@given(scenes(), st.floats(-5, 5), st.floats(-5, 5), st.floats(-180, 180))
@example(NEAR_TIE, 0.0, 0.0, 1.0)
def test_result_moves_with_the_scene(req: GraspRequest, dx: float, dy: float, phi: float) -> None:
    """The values at the optimum move with the scene; the pose does too, except between near-tied optima. p* is the
    nearest point whose depth is within TIE of the best t*, a threshold rule, so a second optimum lying at the
    threshold is in or out by the polygons' error in t*, which a rotation changes (NEAR_TIE: rotating it by 1 deg
    moves p* from 4.21 to 3.91 m from the robot). Then both poses are tied optima of the moved scene, and the one
    nearer the robot was left out by no more than that error."""
    a = _ground(req)
    moved, tf = _moved(req, dx, dy, phi)
    b = answer_grasp(moved)
    ex, ey = tf(a.pose.x, a.pose.y)
    assert (b.c, b.c_star, b.RL) == pytest.approx((a.c, a.c_star, a.RL), abs=2e-3)
    if math.hypot(b.pose.x - ex, b.pose.y - ey) > 5e-3:
        sets = _depth_sets(moved)
        t_star, t_tie = sets.ties()
        depth_a, depth_b = _depth(sets, ex, ey), _depth(sets, b.pose.x, b.pose.y)
        assert depth_b >= t_tie - 1e-5 and depth_a >= t_star - TIE - DEPTH_TOL, "both are tied optima"
        rx, ry = moved.robot.x, moved.robot.y
        nearer = depth_a if math.hypot(ex - rx, ey - ry) < math.hypot(b.pose.x - rx, b.pose.y - ry) else depth_b
        assert nearer == pytest.approx(t_tie, abs=DEPTH_TOL), "the nearer one lies at the tie level"
    else:
        assert abs((b.pose.yaw - a.pose.yaw - phi + 180) % 360 - 180) < 0.5
    assert b.branch == a.branch and b.band == pytest.approx(a.band, abs=1e-3)
    region_a = _polygon(a)
    assert _polygon(b).area == pytest.approx(region_a.area, abs=region_a.length * POLYGON_TOL / 2)


def test_branch_2_near_a_large_table() -> None:
    """The object in the middle of a 1.5 x 1.0 table: the ring's best point is 0.335 m from the edge."""
    req = GraspRequest(robot=Pose2D(0, 3, 0), object=Point3D(0, 0, 0.95), furniture=[Box("T", 0, 0, 0, 1.5, 1.0, 0.9)])
    reply = answer_grasp(req)
    assert reply.c_star == pytest.approx((0.835 - 0.5) / 0.76465, abs=1e-3)
    assert reply.branch == 2 and reply.alpha > 1
    assert reply.pose.y > 0 and abs(reply.pose.x) < 0.01


def test_the_nearest_tied_point_is_exact_where_the_ring_meets_a_grown_edge() -> None:
    """S(0.1) is the ring below the long box's edge y = 0.3 grown to y = 0.2: seen from (0, 3), its nearest
    point is where that line crosses the inner ring circle, exactly (no polygon vertex lies there)."""
    layer = COB3.layer_at(0.95)
    wall_box = Box("Long", 0.0, 0.65, 0.0, 6.0, 0.7, 0.8)
    sets = DepthSets(CutSets(0.0, 0.0, layer, Obstacles([wall_box]), (0.0, 3.0)))
    x, y = sets.nearest(0.1, 0.0, 3.0)
    assert y == pytest.approx(0.2, abs=1e-12)
    assert abs(x) == pytest.approx(math.sqrt(layer.r_in**2 - 0.2**2), abs=1e-12)


@SETTINGS
@given(scenes(), st.floats(0.0, 1.5), st.floats(0.1, 0.5))
def test_clearances_are_the_exact_distances(req: GraspRequest, walk: float, r: float) -> None:
    """The vectorised clearances (numpy, used on the ring samples) agree with shapely's exact distances, a person's
    capsule and the walls included."""
    from services.grounding.obstacles import Capsule
    from shared.geometry import Wall

    assert req.object is not None
    o = req.object
    walls = [Wall((o.x - 2, o.y - 1.5), (o.x + 2, o.y - 1.5))]
    obstacles = Obstacles(req.furniture, req.cylinders, walls, [Capsule("P", (o.x + 1, o.y), (o.x + 1 + walk, o.y + walk), r)])
    rng = np.random.default_rng(0)
    xs, ys = o.x + rng.uniform(-2.5, 2.5, 400), o.y + rng.uniform(-2.5, 2.5, 400)
    idx = np.arange(len(obstacles))
    exact = shapely.distance(obstacles.cores[:, None], shapely.points(xs, ys)[None, :]) - obstacles.radii[:, None]
    assert obstacles.clearances(xs, ys, idx) == pytest.approx(np.maximum(exact.min(axis=0), 0.0), abs=1e-12)
    assert obstacles.clearances(xs, ys, idx[1:2]) == pytest.approx(np.maximum(exact[1], 0.0), abs=1e-12)


def test_what_cut_polygons_prove_about_other_levels_holds() -> None:
    """CutLevels answers some levels from the polygons of others (so that the bisection for t* tests fewer): on the
    stored hard-world scenes (clutter, people), every level it answers so is answered as its own polygon would."""
    from services.grounding.hard_scenes import load_hard_scenes, scene_obstacles
    from services.grounding.optimum import CutLevels

    told = 0
    for scene in load_hard_scenes()[::3]:
        obstacles = scene_obstacles(scene)
        layer = load_profile("sim").layer_at(scene.object.z)
        cuts = CutSets(scene.object.x, scene.object.y, layer, obstacles, (scene.robot.x, scene.robot.y))
        sets = DepthSets(cuts)
        if len(cuts.idx) == 0 or sets.ring.is_empty or cuts.cut(sets.ring, 0.0).is_empty:
            continue
        levels = CutLevels(cuts, sets.ring)
        for t in (0.0, cuts.d_max / 2, cuts.d_max / 4):
            levels.empty(t)
        edges = [t for t in (levels.below - 1e-5, levels.above + 1e-5) if 0.0 <= t <= cuts.d_max]  # nearest the truth's edge
        for t in [*np.linspace(0.0, cuts.d_max, 41), *edges]:
            if t < levels.below or t > levels.above:
                told += 1
                assert levels.empty(t) == cuts.cut(sets.ring, t).is_empty, (scene.trial, t)
    assert told > 100
