"""The fetch task in-process: the thesis's action sequence and mental actions, candidate order,
replanning from changed states, and the typed failures."""

from __future__ import annotations

import math

import pytest

from services.planner.fetch import BadFacts, UnknownObject, mental_actions, plan_fetch, symbol
from services.planner.planner import SEARCHES
from services.planner.search import GoalUnreachable, Limits

OBJECTS = {"item": ["MilkBox0", "Medicine0"], "workspace": ["Table0", "Fridge0", "Dishwasher0"], "place": ["charging", "home", "order"]}
START = [["robot-at", "home"], ["gripper-empty"], ["user-at", "order"], ["candidate", "Medicine0", "Fridge0"]]


def _milk(*workspaces: str) -> list[list[str]]:
    """The start state with MilkBox0's candidate workspaces in the given likelihood order."""
    return START + [["candidate", "MilkBox0", w] for w in workspaces]


def test_get_milk_gives_the_thesis_sequence_with_its_mental_actions() -> None:
    found = plan_fetch("MilkBox0", OBJECTS, _milk("Dishwasher0"), "astar", Limits())
    assert [symbol(n, a) for n, a in found.plan.steps] == [
        "move(base, near, workspace_of(MilkBox0))",
        "search(MilkBox0)",
        "move(base, near, MilkBox0)",
        "grasp(MilkBox0)",
        "put_on_tray(MilkBox0)",
        "move(base, near, order)",
        "deliver(MilkBox0)",
    ]
    assert [mental_actions(n, a) for n, a in found.plan.steps][:3] == [
        ["ground(near, base_poses(search(workspace_of(MilkBox0))))"],
        [],
        ["ground(near, base_region(grasp(MilkBox0)))"],
    ]
    assert found.plan.steps[0] == ("move-to-workspace", ("MilkBox0", "Dishwasher0", "home"))
    assert found.workspace == "Dishwasher0"


POSITIONS = {"home": (0.0, 0.0), "order": (1.47, -0.7), "charging": (-1.0, -1.4), "Table0": (0.65, 1.21), "Fridge0": (-3.2, 1.36), "Dishwasher0": (-3.2, 0.159)}
"""The ipa-kitchen map's positions of the workspaces and places (metres)."""


def _cm(a: str, b: str) -> int:
    """The straight-line distance between two positions in whole centimetres."""
    return round(100 * math.dist(POSITIONS[a], POSITIONS[b]))


@pytest.mark.parametrize("search", list(SEARCHES))
def test_with_positions_the_nearest_candidate_comes_first_and_the_plan_costs_its_travel(search: str) -> None:
    found = plan_fetch("MilkBox0", OBJECTS, _milk("Fridge0", "Dishwasher0", "Table0"), search, Limits(), POSITIONS)
    assert found.workspace == "Table0"  # the least likely but the nearest to home
    assert found.plan.cost == _cm("home", "Table0") + _cm("Table0", "order")
    after_miss = _milk("Fridge0", "Dishwasher0") + [["robot-at", "Table0"]]
    after_miss.remove(["robot-at", "home"])
    again = plan_fetch("MilkBox0", OBJECTS, after_miss, search, Limits(), POSITIONS)
    assert again.workspace == "Dishwasher0"  # nearer to Table0 than the Fridge, though less likely
    assert again.plan.cost == _cm("Table0", "Dishwasher0") + _cm("Dishwasher0", "order")


def test_a_believed_workspace_comes_first_however_far() -> None:
    atoms = _milk("Fridge0", "Table0") + [["believed", "MilkBox0", "Fridge0"]]
    assert plan_fetch("MilkBox0", OBJECTS, atoms, "astar", Limits(), POSITIONS).workspace == "Fridge0"


def test_without_every_position_the_kb_order_decides_and_every_action_costs_one() -> None:
    partial = {k: v for k, v in POSITIONS.items() if k != "Fridge0"}
    found = plan_fetch("MilkBox0", OBJECTS, _milk("Fridge0", "Table0"), "astar", Limits(), partial)
    assert found.workspace == "Fridge0"
    assert found.plan.cost == len(found.plan.steps)


@pytest.mark.parametrize("search", list(SEARCHES))
def test_the_most_likely_candidate_is_tried_first_and_the_next_after_a_miss(search: str) -> None:
    assert plan_fetch("MilkBox0", OBJECTS, _milk("Table0", "Fridge0", "Dishwasher0"), search, Limits()).workspace == "Table0"
    assert plan_fetch("MilkBox0", OBJECTS, _milk("Dishwasher0", "Table0"), search, Limits()).workspace == "Dishwasher0"
    after_miss = _milk("Fridge0", "Dishwasher0") + [["robot-at", "Table0"]]
    after_miss.remove(["robot-at", "home"])
    found = plan_fetch("MilkBox0", OBJECTS, after_miss, search, Limits())
    assert found.workspace == "Fridge0"
    assert found.plan.steps[0] == ("move-to-workspace", ("MilkBox0", "Fridge0", "Table0"))


def test_replanning_from_a_later_state_skips_what_is_done() -> None:
    located = [a for a in _milk("Table0", "Dishwasher0") if a[0] != "robot-at"] + [["robot-at", "Dishwasher0"], ["located", "MilkBox0", "Dishwasher0"]]
    steps = plan_fetch("MilkBox0", OBJECTS, located, "astar", Limits()).plan.steps
    assert [n for n, _ in steps] == ["move-to-object", "grasp", "put-on-tray", "move-to-user", "deliver"]
    assert steps[1] == ("grasp", ("MilkBox0", "Dishwasher0"))
    holding = [["robot-at", "Dishwasher0"], ["holding", "MilkBox0"], ["user-at", "order"]]
    assert [n for n, _ in plan_fetch("MilkBox0", OBJECTS, holding, "astar", Limits()).plan.steps] == ["put-on-tray", "move-to-user", "deliver"]
    done = [["robot-at", "order"], ["delivered", "MilkBox0"], ["gripper-empty"], ["user-at", "order"]]
    assert plan_fetch("MilkBox0", OBJECTS, done, "astar", Limits()).plan.steps == []


def test_no_candidate_left_is_unsolvable_with_the_reason() -> None:
    with pytest.raises(GoalUnreachable, match="goal unreachable.*no candidate workspace is left for MilkBox0"):
        plan_fetch("MilkBox0", OBJECTS, START, "astar", Limits())


def test_unknown_object_and_bad_facts_are_typed() -> None:
    with pytest.raises(UnknownObject, match="'Spoon0'"):
        plan_fetch("Spoon0", OBJECTS, _milk("Table0"), "astar", Limits())
    with pytest.raises(UnknownObject, match="'Table0'"):
        plan_fetch("Table0", OBJECTS, _milk("Table0"), "astar", Limits())
    with pytest.raises(BadFacts, match="unknown predicate"):
        plan_fetch("MilkBox0", OBJECTS, _milk("Table0") + [["teleport", "home"]], "astar", Limits())
    with pytest.raises(BadFacts, match="unknown objects \\['Attic'\\]"):
        plan_fetch("MilkBox0", OBJECTS, _milk("Attic"), "astar", Limits())
    with pytest.raises(BadFacts, match="unknown object type 'robot'"):
        plan_fetch("MilkBox0", OBJECTS | {"robot": ["cob3"]}, _milk("Table0"), "astar", Limits())
