"""The offline CLI: scene files and shipped maps in, the documented JSON out, and the picture."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from shared.cli import main

SCENE = {
    "object": {"x": 0.65, "y": 0.79, "z": 0.84},
    "robot": {"x": 0, "y": 0, "yaw": 0},
    "furniture": [{"name": "Table0", "x": 0.65, "y": 1.21, "yaw": 0, "l": 0.9, "w": 0.9, "h": 0.74}],
    "walls": [{"a": [-1, 2.5], "b": [3, 2.5]}],
}


def _write(tmp_path: Path, scene: dict) -> str:
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene))
    return str(path)


def test_grasp_json_from_a_scene_file(tmp_path: Path) -> None:
    result = CliRunner().invoke(main, ["ground", "grasp", "--scene", _write(tmp_path, SCENE), "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.output)
    assert {"pose", "c", "RL", "alpha", "branch", "band", "region"} <= set(out)
    assert out["region"]["type"] == "MultiPolygon" and out["branch"] == 1
    assert out["pose"]["yaw"] < -80 and out["band"][0] < out["band"][1]


def test_grasp_from_the_shipped_map_matches_the_scene_file(tmp_path: Path) -> None:
    runner = CliRunner()
    from_env = json.loads(runner.invoke(main, ["ground", "grasp", "--env", "ipa-kitchen", "--object", "MilkBox0",
                                               "--robot", "0,0,0", "--json"]).output)
    assert from_env["object"] == SCENE["object"]
    assert from_env["bounded_by"] == ["Table0"]


def test_scan_json(tmp_path: Path) -> None:
    result = CliRunner().invoke(main, ["ground", "scan", "--scene", _write(tmp_path, SCENE), "--parent", "Table0", "--json"])
    out = json.loads(result.output)
    assert len(out["poses"]) + len(out["rejected"]) == 8
    assert all(set(r) == {"x", "y", "yaw", "reason"} for r in out["rejected"])
    assert any(r["reason"].startswith("meets wall") for r in out["rejected"])


def test_errors_are_reported_with_their_code(tmp_path: Path) -> None:
    scene = {**SCENE, "object": {"x": 0.65, "y": 0.79, "z": 1.5}}
    result = CliRunner().invoke(main, ["ground", "grasp", "--scene", _write(tmp_path, scene), "--json"])
    assert result.exit_code != 0 and "unreachable" in result.output and "top" in result.output


def test_plot_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "g.png"
    result = CliRunner().invoke(main, ["plot", "grounding", "--scenario", "exp1", "--object", "MilkBox0", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000
