"""workspace_of and facts follow the coordinator's feedback: not found, detected, grasped, on tray, delivered, moved."""

from __future__ import annotations

import pytest

from services.kb.knowledge_base import KnowledgeBase
from shared.environment import load_environment, load_scenario
from shared.messages.kb import Delivered, Detected, Grasped, Moved, NotFound, OnTray, Reset

from .conftest import Recorder


def _workspaces(kb: KnowledgeBase, obj: str) -> list[str]:
    return [w.furniture.name for w in kb.workspace_of(obj).workspaces]


def _candidates(kb: KnowledgeBase, obj: str) -> list[str]:
    return [a[2] for a in kb.facts(obj).atom_lists() if a[0] == "candidate"]


def test_workspace_of_puts_the_belief_first_then_likelihood(kb: KnowledgeBase) -> None:
    assert _workspaces(kb, "MilkBox0") == ["Table0", "Fridge0", "Dishwasher0"]
    kb.reset(Reset("ipa-kitchen", objects=load_scenario("exp1").belief))
    reply = kb.workspace_of("MilkBox0")
    assert [w.furniture.name for w in reply.workspaces] == ["Dishwasher0", "Table0", "Fridge0"]
    assert [w.believed for w in reply.workspaces] == [True, False, False]
    assert reply.workspaces[0].furniture.h == 0.85
    assert [w.likelihood for w in reply.workspaces[1:]] == sorted((w.likelihood for w in reply.workspaces[1:]), reverse=True)


def test_likely_places_follow_the_object_class(kb: KnowledgeBase) -> None:
    kb.reset(Reset("salford-house"))
    assert _workspaces(kb, "Medicine1")[:3] == ["BedsideTable1", "Bookshelf1", "StudyShelf1"]
    assert "Fridge1" in _workspaces(kb, "MilkBox1") and "Fridge1" not in _workspaces(kb, "Medicine1")
    assert _workspaces(kb, "Cup1")[:2] == ["KitchenCounter1", "Dishwasher1"]


def test_not_found_drops_the_workspace_and_moves_the_estimate(kb: KnowledgeBase) -> None:
    kb.update(NotFound("MilkBox0", "Table0"))
    assert _workspaces(kb, "MilkBox0") == ["Fridge0", "Dishwasher0"]
    assert _candidates(kb, "MilkBox0") == ["Fridge0", "Dishwasher0"]
    loc = kb.location_of("MilkBox0")
    assert (loc.parent, loc.detected, loc.not_found_on) == ("Fridge0", False, ["Table0"])
    assert (loc.location.x, loc.location.y) == (-3.2, 1.36)
    assert loc.location.z == pytest.approx(1.4 + 0.1)
    kb.update(NotFound("MilkBox0", "Dishwasher0"))
    assert kb.location_of("MilkBox0").parent == "Fridge0"
    kb.update(NotFound("MilkBox0", "Fridge0"))
    loc = kb.location_of("MilkBox0")
    assert (loc.status, loc.parent) == ("unknown", "")
    assert _workspaces(kb, "MilkBox0") == [] and _candidates(kb, "MilkBox0") == []


def test_detection_makes_the_location_certain(kb: KnowledgeBase) -> None:
    kb.update(NotFound("MilkBox0", "Table0"))
    kb.update(Detected("MilkBox0", "Dishwasher0", -2.95, 0.2, 0.95))
    loc = kb.location_of("MilkBox0")
    assert (loc.parent, loc.detected, loc.location.x, loc.location.y, loc.location.z) == ("Dishwasher0", True, -2.95, 0.2, 0.95)
    atoms = kb.facts("MilkBox0").atom_lists()
    assert ["located", "MilkBox0", "Dishwasher0"] in atoms
    assert [a for a in atoms if a[0] == "candidate"] == [["candidate", "MilkBox0", "Dishwasher0"]]
    assert _workspaces(kb, "MilkBox0")[0] == "Dishwasher0"


def test_facts_follow_a_whole_fetch(kb: KnowledgeBase) -> None:
    facts = kb.facts()
    assert facts.objects == {
        "item": ["MilkBox0"],
        "workspace": ["Dishwasher0", "Fridge0", "Oven0", "Sink0", "Sofa0", "Stove0", "Table0"],
        "place": ["charging", "home", "order"],
    }
    assert facts.atom_lists() == [["robot-at", "home"], ["candidate", "MilkBox0", "Table0"], ["candidate", "MilkBox0", "Fridge0"],
                           ["candidate", "MilkBox0", "Dishwasher0"], ["believed", "MilkBox0", "Table0"], ["gripper-empty"], ["user-at", "order"]]
    kb.update(Moved("Table0"))
    kb.update(Detected("MilkBox0", "Table0", 0.65, 0.79, 0.84))
    kb.update(Grasped("MilkBox0"))
    atoms = kb.facts().atom_lists()
    assert ["robot-at", "Table0"] in atoms and ["holding", "MilkBox0"] in atoms
    assert ["gripper-empty"] not in atoms and not [a for a in atoms if a[0] in ("located", "candidate")]
    assert kb.location_of("MilkBox0").status == "grasped"
    kb.update(OnTray("MilkBox0"))
    atoms = kb.facts().atom_lists()
    assert ["on-tray", "MilkBox0"] in atoms and ["gripper-empty"] in atoms and ["holding", "MilkBox0"] not in atoms
    kb.update(Moved("order"))
    kb.update(Delivered("MilkBox0"))
    assert kb.facts().atom_lists() == [["robot-at", "order"], ["delivered", "MilkBox0"], ["gripper-empty"], ["user-at", "order"]]
    assert kb.location_of("MilkBox0").status == "delivered"


def test_facts_for_one_item_only(kb: KnowledgeBase) -> None:
    kb.reset(Reset("salford-house"))
    facts = kb.facts("Cup1")
    assert facts.objects["item"] == ["Cup1"]
    assert {a[1] for a in facts.atom_lists() if a[0] == "candidate"} == {"Cup1"}
    assert len(kb.facts().objects["item"]) == 8


def test_facts_give_the_position_of_every_workspace_and_place(kb: KnowledgeBase) -> None:
    facts = kb.facts("MilkBox0")
    env = load_environment("ipa-kitchen")
    assert set(facts.positions) == set(facts.objects["workspace"]) | set(facts.objects["place"])
    assert facts.position_table()["Fridge0"] == next((f.x, f.y) for f in env.furniture if f.name == "Fridge0")
    assert facts.position_table()["order"] == next((p.x, p.y) for p in env.places if p.name == "order")


def test_the_belief_is_marked_until_a_search_for_the_item_fails(kb: KnowledgeBase) -> None:
    kb.reset(Reset("ipa-kitchen", objects=load_scenario("exp1").belief))
    assert [a for a in kb.facts("MilkBox0").atom_lists() if a[0] == "believed"] == [["believed", "MilkBox0", "Dishwasher0"]]
    kb.update(NotFound("MilkBox0", "Dishwasher0"))
    assert [a for a in kb.facts("MilkBox0").atom_lists() if a[0] == "believed"] == []


def test_every_change_is_an_event_in_version_order(kb: KnowledgeBase, events: Recorder) -> None:
    kb.update(Moved("Sofa0"))
    kb.update(Grasped("MilkBox0"))
    assert [e.version for e in events.events] == [1, 2, 3] == list(range(1, kb.version + 1))
    assert [type(e.change).__name__ for e in events.events] == ["Reset", "Moved", "Grasped"]
    assert events.events[1].change == Moved("Sofa0")
