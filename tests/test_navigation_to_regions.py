"""The simulator drives into a region the grounding really produced: experiment 3's thin region is entered at
its nearest free point, and the hard world's groundings are where the simulated base can stand (crosses the grounding
and the simulator, so it lives with the cross-service tests)."""

from __future__ import annotations

import math

import msgspec
import shapely

from services.grounding.answers import answer_grasp
from services.grounding.hard_scenes import PROFILE, ground_scene, load_hard_scenes
from services.grounding.scene import scenario_scene
from services.sim.navigation import FREE, NavMap
from services.sim.robot import BASE_RADIUS
from services.sim.timing import TimeModel
from shared.environment import load_environment
from shared.errors import DomainError
from shared.geometry import Point3D, Pose2D
from shared.profile import load_profile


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


def test_every_stored_hard_world_grounding_is_where_the_simulated_base_can_stand() -> None:
    """The grounding and the simulator's navigation take the same footprints and the same base, a disc of the profile's
    base_radius: over the stored hard-world scenes (services/grounding/hard_scenes.json), p* and every corner of R* are
    that far from the furniture and walls of the sim's map, so the base can drive to any of them; unless no point of
    the thesis's R* is (the base fits nowhere in that grasp type's region), where nothing is moved or cut."""
    navs: dict[str, NavMap] = {}
    fits = fits_nowhere = 0
    for scene in load_hard_scenes():
        nav = navs.setdefault(scene.env, NavMap(load_environment(scene.env), load_profile(PROFILE).base_radius))
        try:
            g = ground_scene(scene)
        except DomainError:
            continue
        corners = shapely.get_coordinates(g.region.polygon)
        free = [nav.clearance(x, y) >= nav.radius - 1e-9 for x, y in [(g.pose.x, g.pose.y), *corners]]
        if all(free):
            fits += 1
            assert nav.blocker(g.pose.x, g.pose.y) is None
        else:
            assert not any(free), f"trial {scene.trial}: the base fits at {sum(free)} of {len(free)} points of p* and R*"
            fits_nowhere += 1
    assert fits > 5 * fits_nowhere > 0, (fits, fits_nowhere)
