"""Fixtures: a real knowledge base on disk in a temporary directory."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from services.kb.knowledge_base import KnowledgeBase
from shared.messages.kb import KbEvent, Reset


class Recorder:
    """Collects the KB's change events."""

    def __init__(self) -> None:
        self.events: list[KbEvent] = []

    def __call__(self, event: KbEvent) -> None:
        self.events.append(event)


@pytest.fixture
def events() -> Recorder:
    return Recorder()


@pytest.fixture
def kb(tmp_path: Path, events: Recorder) -> Iterator[KnowledgeBase]:
    """A KB on disk, reset to the IPA kitchen, with a short SPARQL deadline."""
    base = KnowledgeBase(tmp_path / "store", on_change=events, sparql_timeout_s=1.0, sparql_row_cap=50)
    base.reset(Reset("ipa-kitchen"))
    yield base
    base.close()
