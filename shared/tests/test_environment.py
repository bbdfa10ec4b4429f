"""The shipped maps and scenarios: the thesis's Tables 6.1 and 6.2 (docs/design.md §4), derived altitudes, clear errors for unknown names."""

from __future__ import annotations

import math

import pytest

from shared.environment import environment_names, load_environment, load_scenario, scenario_names
from shared.geometry import Box


def test_every_shipped_map_and_scenario_loads_and_names_real_things():
    assert {"ipa-kitchen", "milan-home"} <= set(environment_names())
    for name in scenario_names():
        sc = load_scenario(name)
        env = load_environment(sc.env)
        for obj in sc.truth + sc.belief:
            env.piece(obj.parent)  # raises if the support is not in the map


@pytest.mark.parametrize("scenario, obj, z", [("exp1", "MilkBox0", 0.95), ("exp2", "MilkBox0", 0.84), ("exp3", "Medicine0", 0.86)])
def test_object_altitude_is_support_height_plus_half_the_object(scenario, obj, z):
    sc = load_scenario(scenario)
    env = load_environment(sc.env)
    placed = next(o for o in sc.truth if o.name == obj)
    assert env.altitude(placed) == pytest.approx(z)


def test_unknown_names_list_the_known_ones():
    with pytest.raises(ValueError, match="known: .*ipa-kitchen"):
        load_environment("atlantis")
    with pytest.raises(ValueError, match="known: .*exp2"):
        load_scenario("exp9")
    with pytest.raises(KeyError, match="Table0"):
        load_environment("ipa-kitchen").piece("Throne0")


def test_box_corners_follow_yaw_with_l_along_the_pieces_own_x():
    shelf = Box("shelf", 8.6, 2.5, 90.0, 1.5, 0.4, 0.8)  # docs/design.md §4: the long side along y
    xs = [x for x, _ in shelf.corners()]
    ys = [y for _, y in shelf.corners()]
    assert max(xs) - min(xs) == pytest.approx(0.4) and max(ys) - min(ys) == pytest.approx(1.5)
    assert math.isclose(min(xs), 8.4)
