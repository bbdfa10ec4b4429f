"""The FRS memberships, layer selection and the profile file format."""

from __future__ import annotations

import json

import pytest

from services.grounding.frs import closeness, facing, reachability, working_heading
from shared.geometry import wrap_deg
from shared.profile import BadProfile, UnknownProfile, UnreachableAltitude, decode_profile, load_profile, profile_names


@pytest.fixture
def cob3():
    return load_profile("cob3")


def test_cob3_layers_match_spec(cob3) -> None:
    assert cob3.layer_at(0.95).r_c == 0.80
    assert cob3.layer_at(0.84).r_c == 0.695
    assert cob3.layer_at(0.85).name == "higher-middle"
    assert cob3.layer_at(0.75).name == "lower-middle"
    assert round(cob3.layer_at(0.95).r_in, 2) == 0.76 and round(cob3.layer_at(0.95).r_out, 2) == 0.84
    assert "cob3" in profile_names()


@pytest.mark.parametrize("z, layer", [(1.10, "top"), (1.5, "top"), (0.74, "bottom"), (0.1, "bottom")])
def test_unreachable_layers_name_the_layer_and_bounds(cob3, z: float, layer: str) -> None:
    with pytest.raises(UnreachableAltitude, match=layer) as err:
        cob3.layer_at(z)
    assert "[" in str(err.value) and ")" in str(err.value)


def test_closeness_is_the_trapezoid(cob3) -> None:
    layer = cob3.layer_at(0.95)
    assert closeness(layer.r_c, layer) == 1.0
    assert closeness(layer.r_c + layer.plateau, layer) == 1.0
    assert closeness(layer.r_c - layer.support - 1e-9, layer) == 0.0
    mid = layer.r_c + (layer.plateau + layer.support) / 2
    assert closeness(mid, layer) == pytest.approx(0.5)


def test_facing_is_triangular_and_wraps(cob3) -> None:
    assert facing(0.0, cob3) == 1.0
    assert facing(5.0, cob3) == pytest.approx(0.5)
    assert facing(-10.0, cob3) == 0.0
    assert facing(360.0 + 2.0, cob3) == pytest.approx(0.8)
    assert wrap_deg(540.0) == 180.0 and wrap_deg(-180.0) == 180.0


def test_cob3_works_over_its_back(cob3) -> None:
    """Thesis exp. 1: base (-2.11, 0.2) for an object at (-2.95, 0.2) heads 0°."""
    assert working_heading(-2.11, 0.2, -2.95, 0.2, cob3) == pytest.approx(0.0)
    layer = cob3.layer_at(0.95)
    assert reachability(-2.15, 0.2, 0.0, -2.95, 0.2, layer, cob3) == 1.0
    assert reachability(-2.15, 0.2, 180.0, -2.95, 0.2, layer, cob3) == 0.0


def test_profile_format_is_checked() -> None:
    good = {"name": "x", "working_direction_deg": 0, "orientation_tolerance_deg": 15, "base_radius": 0.3,
            "layers": [{"name": "all", "z_min": None, "z_max": None, "reachable": True,
                        "r_c": 0.5, "plateau": 0.02, "support": 0.05}]}
    assert decode_profile(json.dumps(good).encode()).layer_at(3.0).r_c == 0.5
    bad = json.loads(json.dumps(good))
    bad["layers"][0]["support"] = 0.01
    with pytest.raises(BadProfile, match="plateau < support"):
        decode_profile(json.dumps(bad).encode())
    with pytest.raises(BadProfile):
        decode_profile(b'{"name": "x"}')
    with pytest.raises(UnknownProfile, match="cob3"):
        load_profile("nosuchrobot")
