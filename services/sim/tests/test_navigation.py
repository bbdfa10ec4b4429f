"""Grid planner: collision-free paths around inflated furniture, typed refusals, region entry (also of regions
too thin to hold a grid-cell centre), path prefixes, time model."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from services.sim.errors import SimFailure
from services.sim.navigation import FREE, NavMap, Path
from services.sim.robot import BASE_RADIUS
from services.sim.timing import TimeModel
from shared.environment import load_environment


@pytest.fixture(scope="module")
def kitchen() -> NavMap:
    return NavMap(load_environment("ipa-kitchen"), BASE_RADIUS)


def _clearances(nav: NavMap, points: list[tuple[float, float]]) -> list[float]:
    return [nav.union.distance(shapely.LineString([a, b])) for a, b in zip(points, points[1:])]


def _free_centres(nav: NavMap, region: shapely.Geometry) -> int:
    """How many collision-free grid-cell centres lie inside the region."""
    return int((shapely.contains_xy(region, nav.cx, nav.cy) & (nav.state == FREE)).sum())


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


def test_synthetic_strip_between_cell_centres_is_entered(kitchen: NavMap) -> None:
    i, _ = kitchen.cell(-2.0, 0.0)
    x = float(kitchen.cx[i, 0]) + 0.01
    strip = shapely.box(x, -0.3, x + 0.01, 0.6)
    assert _free_centres(kitchen, strip) == 0
    path = kitchen.into_region((0.0, 0.0), strip)
    end = path.points[-1]
    assert strip.contains(shapely.Point(end)) and kitchen.blocker(*end) is None
    assert min(_clearances(kitchen, path.points)) >= BASE_RADIUS - 1e-6
    assert end[0] > x + 0.005 and strip.exterior.distance(shapely.Point(end)) <= 0.002  # at its near edge
    assert path.length < math.dist((0.0, 0.0), (x + 0.01, 0.0)) + 0.1


def test_strip_inside_the_inflated_furniture_is_refused(kitchen: NavMap) -> None:
    with pytest.raises(SimFailure) as err:
        kitchen.into_region((0.0, 0.0), shapely.box(-2.95, 0.0, -2.94, 0.3))
    assert err.value.code == "bad_request" and "no collision-free" in err.value.message


def test_prefix_is_the_driven_part_of_the_path() -> None:
    path = Path([(0.0, 0.0), (1.0, 0.0), (1.0, 2.0)])
    assert path.prefix(0.0).points[-1] == (0.0, 0.0)
    half = path.prefix(0.5)
    assert half.points == [(0.0, 0.0), (1.0, 0.0), (1.0, 0.5)] and half.length == pytest.approx(1.5)
    assert path.prefix(1.0).points[-1] == pytest.approx((1.0, 2.0))
    assert path.prefix(2.0).length == pytest.approx(path.length)


def test_progress_waits_for_start_up_then_runs_evenly() -> None:
    model = TimeModel()
    length, turn = 0.6, 30.0
    total = model.travel(length, turn, False)
    assert model.progress(model.startup_s / 2, length, turn) == 0.0
    assert model.progress(model.startup_s + (total - model.startup_s) / 2, length, turn) == pytest.approx(0.5)
    assert model.progress(total, length, turn) == 1.0
    assert np.all(np.diff([model.progress(t, length, turn) for t in np.linspace(0, total, 20)]) >= 0)


def test_free_is_blocker_finding_nothing_for_many_points_at_once(kitchen: NavMap) -> None:
    rng = np.random.default_rng(0)
    lo_x, lo_y, hi_x, hi_y = kitchen.bounds.bounds
    xs, ys = rng.uniform(lo_x - 0.5, hi_x + 0.5, 2000), rng.uniform(lo_y - 0.5, hi_y + 0.5, 2000)
    free = kitchen.free(xs, ys)
    assert free.any() and not free.all()
    assert list(free) == [kitchen.blocker(float(x), float(y)) is None for x, y in zip(xs, ys, strict=True)]
