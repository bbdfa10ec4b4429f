"""Grid planner: collision-free paths around inflated furniture, typed refusals, region entry, time model."""

from __future__ import annotations

import math

import pytest
import shapely

from services.sim.errors import SimFailure
from services.sim.navigation import NavMap
from services.sim.robot import BASE_RADIUS
from services.sim.timing import TimeModel
from shared.environment import load_environment


@pytest.fixture(scope="module")
def kitchen() -> NavMap:
    return NavMap(load_environment("ipa-kitchen"), BASE_RADIUS)


def _clearances(nav: NavMap, points: list[tuple[float, float]]) -> list[float]:
    return [nav.union.distance(shapely.LineString([a, b])) for a, b in zip(points, points[1:])]


def test_path_goes_around_the_table_with_base_clearance(kitchen: NavMap) -> None:
    path = kitchen.to_pose((0.65, 0.2), (0.65, 2.05))
    assert path.points[0] == (0.65, 0.2) and path.points[-1] == (0.65, 2.05)
    assert min(_clearances(kitchen, path.points)) >= BASE_RADIUS - 1e-6
    assert path.length > 1.85 + 0.3  # the straight line crosses Table0


def test_target_inside_furniture_is_refused_with_the_piece_named(kitchen: NavMap) -> None:
    with pytest.raises(SimFailure) as err:
        kitchen.to_pose((0.0, 0.0), (-3.2, 0.159))
    assert err.value.code == "unreachable" and "Dishwasher0" in err.value.message


def test_target_off_the_map_is_refused(kitchen: NavMap) -> None:
    with pytest.raises(SimFailure, match="map edge"):
        kitchen.to_pose((0.0, 0.0), (9.0, 0.0))


def test_region_on_furniture_only_is_empty(kitchen: NavMap) -> None:
    with pytest.raises(SimFailure) as err:
        kitchen.into_region((0.0, 0.0), shapely.box(-3.4, 0.0, -3.0, 0.3))
    assert err.value.code == "bad_request" and "no collision-free" in err.value.message


def test_region_is_done_on_entry(kitchen: NavMap) -> None:
    region = shapely.box(-2.2, -0.3, -1.9, 0.6)
    path = kitchen.into_region((0.0, 0.0), region)
    end = shapely.Point(path.points[-1])
    assert region.contains(end)
    assert region.exterior.distance(end) <= 0.02
    assert path.length < 1.95


def test_region_costs_less_time_than_the_exact_pose() -> None:
    model = TimeModel()
    region, exact = model.travel(0.17, 0.0, False), model.travel(0.19, 0.0, True)
    assert exact - region >= model.alignment_s
    assert math.isclose(model.travel(0.3, 0.0, False), model.startup_s + 1.0)
