"""A clone with nothing beside it is the whole product: no tracked file reaches outside the repository for
data, and design references point at the thesis or at the repository's own docs/."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PARENT, SIBLING, DESIGN = "..", "shared", "SPEC"
OUTSIDE = re.compile(rf"{re.escape(PARENT)}/{SIBLING}\b|\b{DESIGN}\b(?: ?\d|\s+section)")
"""A path to the folder beside the repository, or a section of the design file kept there."""


def _tracked() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [ROOT / line for line in out.splitlines() if (ROOT / line).is_file()]


def test_no_tracked_text_file_refers_outside_the_repository() -> None:
    offences = []
    for path in _tracked():
        if path.suffix not in {".py", ".md", ".toml", ".json", ".pddl", ".ttl", ".yml", ".yaml", ".txt", ""}:
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        offences += [f"{path.relative_to(ROOT)}:{n}" for n, line in enumerate(text.splitlines(), 1)
                     if OUTSIDE.search(line)]
    assert offences == []


def test_the_pattern_catches_what_it_is_for() -> None:
    assert OUTSIDE.search(f"IPC = {PARENT}/{SIBLING}/benchmarks")
    assert OUTSIDE.search(f"the re-check of {DESIGN} 4.5")
    assert not OUTSIDE.search("the re-check of thesis eq. 4.4 (docs/design.md §2.5)")
