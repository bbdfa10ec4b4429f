"""`srs diagram` draws the deployments from the registry; the README shows the committed picture."""

from __future__ import annotations

from pathlib import Path

from shared.launcher.diagram import draw
from shared.launcher.registry import DEFAULT_REGISTRY, load_registry

ROOT = Path(__file__).resolve().parents[2]


def test_the_diagram_is_drawn_and_the_readme_shows_it(tmp_path):
    out = tmp_path / "d.png"
    draw(load_registry(DEFAULT_REGISTRY), out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000
    assert (ROOT / "docs" / "deployments.png").exists() and "docs/deployments.png" in (ROOT / "README.md").read_text()
