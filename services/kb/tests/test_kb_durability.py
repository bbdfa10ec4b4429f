"""Acknowledged updates survive SIGKILL; concurrent updates are serialised; bad updates change nothing."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import pytest

from services.kb.knowledge_base import KnowledgeBase
from shared.errors import DomainError
from shared.messages.kb import Change, Detected, Grasped, Moved, NotFound, OnTray, Reset

from .conftest import Recorder

_WRITER = textwrap.dedent("""
    import sys
    from pathlib import Path
    from services.kb.knowledge_base import KnowledgeBase
    from shared.messages.kb import Detected, Reset
    kb = KnowledgeBase(Path(sys.argv[1]))
    kb.reset(Reset("ipa-kitchen"))
    while True:
        version = kb.version + 1
        kb.update(Detected("MilkBox0", "Table0", float(version), 0.79, 0.84))
        print(version, flush=True)
""")


def test_acknowledged_updates_survive_kill_9(tmp_path: Path) -> None:
    store = tmp_path / "store"
    writer = subprocess.Popen([sys.executable, "-c", _WRITER, str(store)], stdout=subprocess.PIPE, text=True)
    try:
        acked = [int(writer.stdout.readline()) for _ in range(200)]
        os.kill(writer.pid, signal.SIGKILL)
    finally:
        writer.kill()
        writer.wait()
    assert acked == list(range(acked[0], acked[0] + 200))
    kb = KnowledgeBase(store)
    try:
        assert kb.version >= acked[-1]
        assert kb.location_of("MilkBox0").location.x == float(kb.version), "the state matches the version: no torn write"
        kb.update(Moved("Sofa0"))
        assert kb.places().robot_at == "Sofa0"
    finally:
        kb.close()


def test_state_persists_across_a_clean_reopen(tmp_path: Path) -> None:
    kb = KnowledgeBase(tmp_path / "store")
    kb.reset(Reset("milan-home"))
    kb.update(Detected("Medicine0", "IkeaShelfMilan", 8.47, 2.5, 0.86))
    kb.close()
    again = KnowledgeBase(tmp_path / "store")
    try:
        assert again.version == 2
        assert again.location_of("Medicine0").detected
        assert again.spatial_info_of().map == "milan-home"
    finally:
        again.close()


def test_concurrent_updates_are_serialised(kb: KnowledgeBase, events: Recorder) -> None:
    kb.reset(Reset("salford-house"))
    objects = [o.name for o in kb.objects().objects]
    start = kb.version
    barrier = threading.Barrier(len(objects))
    errors: list[Exception] = []

    def worker(obj: str) -> None:
        barrier.wait()
        try:
            for _ in range(10):
                kb.update(Grasped(obj))
                kb.update(OnTray(obj))
        except Exception as exc:
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(o,)) for o in objects]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert kb.version == start + 20 * len(objects)
    assert [e.version for e in events.events] == list(range(1, kb.version + 1))
    assert {o.status for o in kb.objects().objects} == {"on_tray"}


@pytest.mark.parametrize("change", [
    Detected("Ghost0", "Table0", 0.0, 0.0, 0.8),
    Detected("MilkBox0", "Piano0", 0.0, 0.0, 0.8),
    Detected("MilkBox0", "home", 0.0, 0.0, 0.8),
    NotFound("MilkBox0", "MilkBox0"),
    Grasped("Table0"),
    OnTray("bad name with spaces"),
    Moved("Attic"),
    Moved("MilkBox0"),
])
def test_unknown_individuals_are_refused_and_change_nothing(kb: KnowledgeBase, events: Recorder, change: Change) -> None:
    before = (kb.version, kb.objects(), kb.places(), kb.facts(), len(events.events))
    with pytest.raises(DomainError) as err:
        kb.update(change)
    assert err.value.code == "not_found"
    assert (kb.version, kb.objects(), kb.places(), kb.facts(), len(events.events)) == before
