"""The base footprint radius is profile data: required, checked, the one number the simulator builds its base
from and the fleet's margin between robots is derived from."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from services.sim.fleet import CLEARANCE
from services.sim.robot import BASE_RADIUS, URDF
from shared.fleet_margin import ROBOT_CLEARANCE, margin
from shared.profile import BadProfile, decode_profile, load_profile, profile_names

GOOD = {"name": "x", "working_direction_deg": 0, "orientation_tolerance_deg": 15, "base_radius": 0.25,
        "layers": [{"name": "all", "z_min": None, "z_max": None, "reachable": True, "r_c": 0.5, "plateau": 0.02, "support": 0.05}]}


def _with(**fields: object) -> bytes:
    return json.dumps({**GOOD, **fields}).encode()


def test_a_profile_needs_a_positive_base_radius() -> None:
    assert decode_profile(_with()).base_radius == 0.25
    missing = {k: v for k, v in GOOD.items() if k != "base_radius"}
    with pytest.raises(BadProfile, match="base_radius"):
        decode_profile(json.dumps(missing).encode())
    for bad in (0.0, -0.3):
        with pytest.raises(BadProfile, match="base radius"):
            decode_profile(_with(base_radius=bad))


def test_every_shipped_profile_has_its_base() -> None:
    assert {n: load_profile(n).base_radius > 0 for n in profile_names()} == dict.fromkeys(profile_names(), True)


def test_the_simulator_builds_its_base_from_its_profile() -> None:
    """The sim's BASE_RADIUS is the sim profile's, and the URDF's base cylinder (collision and visual) has it."""
    assert load_profile("sim").base_radius == BASE_RADIUS
    base = next(link for link in ET.parse(URDF).getroot().iter("link") if link.get("name") == "base_link")
    radii = {float(c.get("radius", "nan")) for c in base.iter("cylinder")}
    assert radii == {BASE_RADIUS}


def test_the_fleet_margin_is_both_bases_and_the_clearance() -> None:
    small = decode_profile(_with(base_radius=0.2))
    big = decode_profile(_with(base_radius=0.4))
    assert margin(small, big) == margin(big, small) == pytest.approx(0.6 + ROBOT_CLEARANCE)
    assert CLEARANCE == ROBOT_CLEARANCE  # the sim's drives keep the same clearance the groundings do
    sim = load_profile("sim")
    assert margin(sim, sim) == pytest.approx(2 * BASE_RADIUS + CLEARANCE)
