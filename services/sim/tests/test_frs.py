"""The Ch. 3 FRS build on the simulated robot (a coarse, quick run) and the shipped profile."""

from __future__ import annotations

from pathlib import Path

import msgspec
import numpy as np
import pytest
from click.testing import CliRunner

from services.sim.cli import frs
from services.sim.frs import AltitudeResult, BuildGrid, build_altitudes, fit_profile, load_sim_profile
from services.sim.frs_plot import plot_all
from services.sim.grasping import GRASP_TYPES
from shared.profile import decode_profile

GRID = BuildGrid(resolution=0.05)


@pytest.fixture(scope="module")
def coarse() -> list[AltitudeResult]:
    return build_altitudes([0.95, 1.45], GRID)


def test_hdz_is_the_intersection_of_four_distinct_workspaces(coarse: list[AltitudeResult]) -> None:
    mid = coarse[0]
    assert np.array_equal(mid.hdz, np.logical_and.reduce([mid.workspaces[t] for t in GRASP_TYPES]))
    assert mid.hdz.any()
    assert not np.array_equal(mid.workspaces["front"], mid.workspaces["top"])
    assert all(mid.workspaces[t].sum() > mid.hdz.sum() for t in GRASP_TYPES)


def test_ring_lands_at_a_care_o_bot_like_radius(coarse: list[AltitudeResult]) -> None:
    ring = coarse[0].ring
    assert ring.optimal is not None and ring.optimal[0] < 0  # behind the base: it works over its back
    assert 0.65 <= ring.r_c <= 0.9
    assert 0 < ring.plateau < ring.support < 0.15
    assert coarse[1].ring.optimal is None  # 1.45 m is above what the arm reaches with all four types


def test_fitted_profile_has_a_reachable_and_an_unreachable_layer(coarse: list[AltitudeResult]) -> None:
    profile = decode_profile(msgspec.json.encode(fit_profile(coarse, resolution=GRID.resolution)))
    low, high = profile.layers
    assert low.reachable and low.z_min is None and low.z_max == pytest.approx(1.2)
    assert not high.reachable and high.z_max is None
    assert profile.working_direction_deg == 180.0
    assert profile.layer_at(0.95).r_c == pytest.approx(coarse[0].ring.r_c, abs=1e-3)


def test_plots_one_picture_per_altitude(coarse: list[AltitudeResult], tmp_path: Path) -> None:
    paths = plot_all(coarse, GRID, tmp_path)
    assert [p.name for p in paths] == ["frs-z0.95.png", "frs-z1.45.png"]
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths)


def test_shipped_profile_agrees_with_a_coarse_build(coarse: list[AltitudeResult]) -> None:
    shipped = load_sim_profile().layer_at(0.95)
    assert shipped.r_c == pytest.approx(coarse[0].ring.r_c, abs=0.05)


def test_build_command_writes_profile_and_pictures(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    result = CliRunner().invoke(frs, ["build", "--resolution", "0.05", "--z-min", "0.9", "--z-max", "0.9", "--out", str(out), "--plots", str(tmp_path)])
    assert result.exit_code == 0, result.output
    profile = decode_profile(out.read_bytes())
    assert [layer.reachable for layer in profile.layers] == [True]
    assert (tmp_path / "frs-z0.90.png").is_file()


def test_each_grasp_type_keeps_its_own_ring_around_the_hdz_g(coarse: list[AltitudeResult]) -> None:
    """By the final-configuration check (the shipped profile's per-type rings come from the motion instead:
    test_frs_motion.py)."""
    fitted = fit_profile(coarse, resolution=0.05)
    for layer in (lay for lay in fitted.layers if lay.reachable):
        assert sorted(r.grasp_type for r in layer.grasp_types) == sorted(GRASP_TYPES)
        for ring in layer.grasp_types:  # a type's workspace holds the HDZ-g, so its band holds the HDZ-g's
            assert ring.r_c - ring.support <= layer.r_c - layer.support + 0.05
            assert ring.r_c + ring.support >= layer.r_c + layer.support - 0.05
        assert layer.for_types(list(GRASP_TYPES)) == layer
        front = next(r for r in layer.grasp_types if r.grasp_type == "front")
        alone = layer.for_types(["front"])
        assert (alone.r_c, alone.plateau, alone.support) == (front.r_c, front.plateau, front.support)
