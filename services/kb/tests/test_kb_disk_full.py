"""A full disk: KB writes fail as `unavailable` (nothing changed), `_health` says unhealthy, and once space is
back the next write works without a restart; every acknowledged write is still there after a restart."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from services.kb.knowledge_base import KnowledgeBase
from shared.errors import DomainError
from shared.messages.kb import Detected, Reset
from shared.testing import fill_disk, mounted_tmpfs


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 16 MB tmpfs of our own, unmounted afterwards."""
    with mounted_tmpfs(tmp_path, 16) as mnt:
        yield mnt


def test_a_full_disk_refuses_writes_then_they_work_again_without_a_restart(small_disk: Path) -> None:
    store = small_disk / "store"
    kb = KnowledgeBase(store)
    try:
        kb.reset(Reset("ipa-kitchen"))
        acked = kb.update(Detected("MilkBox0", "Table0", 0.7, 0.8, 0.84)).version
        filler = fill_disk(small_disk)
        with pytest.raises(DomainError) as err:
            kb.update(Detected("MilkBox0", "Table0", 0.1, 0.1, 0.84))
        assert err.value.code == "unavailable" and kb.problem is not None
        assert kb.location_of("MilkBox0").location.x == pytest.approx(0.7)  # nothing changed
        filler.unlink()
        after = kb.update(Detected("MilkBox0", "Table0", 0.6, 0.9, 0.84)).version
        assert kb.problem is None and after == acked + 1
        assert kb.location_of("MilkBox0").location.x == pytest.approx(0.6)
    finally:
        kb.close()
    again = KnowledgeBase(store)
    try:
        assert again.version == acked + 1 and again.location_of("MilkBox0").location.x == pytest.approx(0.6)
    finally:
        again.close()
