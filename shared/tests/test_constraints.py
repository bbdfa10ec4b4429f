"""constraints.txt is complete: every distribution installed here is pinned there at the version installed, so the
image and `make` install the same versions (pip, setuptools and wheel, the installer's own tools, excepted)."""

from __future__ import annotations

import re
from importlib import metadata
from pathlib import Path

from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[2]
TOOLS = {"pip", "setuptools", "wheel", "srs-zenoh"}


def _pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            m = re.fullmatch(r"([A-Za-z0-9_.\-]+)==([^\s;]+)", line.strip())
            assert m, f"not a NAME==VERSION pin: {line!r}"
            pins[canonicalize_name(m.group(1))] = m.group(2)
    return pins


def test_every_installed_distribution_is_pinned_at_its_version() -> None:
    pins = _pins()
    installed = {canonicalize_name(d.metadata["Name"]): d.version for d in metadata.distributions()}
    unpinned = {n: v for n, v in installed.items() if n not in TOOLS and pins.get(n) != v}
    assert not unpinned, f"add to constraints.txt (or fix the pin): {unpinned}"


def test_every_dependency_of_the_project_is_pinned() -> None:
    """Also what a fresh install would bring: each requirement of pyproject (with the test extra) has a pin."""
    pins = _pins()
    requirements = metadata.requires("srs-zenoh") or []
    names = {canonicalize_name(re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0]) for r in requirements}
    assert names and not names - set(pins), f"unpinned requirements: {sorted(names - set(pins))}"
