"""The simulator drives into a region the grounding really produced: experiment 3's thin region is entered at
its nearest free point (crosses the grounding and the simulator, so it lives with the cross-service tests)."""

from __future__ import annotations

import math

import msgspec
import shapely

from services.grounding.answers import answer_grasp
from services.grounding.scene import scenario_scene
from services.sim.navigation import FREE, NavMap
from services.sim.robot import BASE_RADIUS
from services.sim.timing import TimeModel
from shared.environment import load_environment
from shared.geometry import Point3D, Pose2D


def _free_centres(nav: NavMap, region: shapely.Geometry) -> int:
    """How many collision-free grid-cell centres lie inside the region."""
    return int((shapely.contains_xy(region, nav.cx, nav.cy) & (nav.state == FREE)).sum())


def _clearances(nav: NavMap, points: list[tuple[float, float]]) -> list[float]:
    return [nav.union.distance(shapely.LineString([a, b])) for a, b in zip(points, points[1:])]


def test_grounded_thin_region_of_experiment_3_is_entered_at_its_nearest_point() -> None:
    """Experiment 3's grounded region (the medicine detected 4 mm off, within e_obj) is a strip about 1 cm wide
    that holds no cell centre: the base still enters it, from the search pose, done on entry."""
    nav = NavMap(load_environment("milan-home"), BASE_RADIUS)
    scene = scenario_scene("exp3", "Medicine0")
    assert scene.object is not None
    seen = Point3D(scene.object.x + 0.004, scene.object.y, scene.object.z)
    grounding = answer_grasp(msgspec.structs.replace(scene, robot=Pose2D(7.8, 2.5, 180.0), object=seen))
    (rings,) = grounding.region.coordinates()
    region = shapely.Polygon(rings[0], rings[1:])
    assert _free_centres(nav, region) == 0
    path = nav.into_region((7.8, 2.5), region)
    end = path.points[-1]
    assert region.contains(shapely.Point(end)) and nav.blocker(*end) is None
    assert min(_clearances(nav, path.points)) >= BASE_RADIUS - 1e-6
    assert path.length < 0.2
    model = TimeModel()
    assert model.travel(path.length, 0.0, False) < model.travel(math.dist((7.8, 2.5), (grounding.pose.x, grounding.pose.y)), 0.0, True) - 15.0
