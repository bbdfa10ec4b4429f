"""A fleet in one home: the KB knows where each robot is and what it holds, from the robot each change names;
the home's own robot is unchanged by the others' feedback, and one robot's reset keeps the others; over the
service too."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.kb.knowledge_base import KnowledgeBase
from services.kb.service import build
from services.kb.vocabulary import ROBOT_NAME
from shared.errors import DomainError
from shared.geometry import Outline, Point2
from shared.messages import kb as m
from shared.outlines import BadOutline
from shared.testing import rpc_client, running_router, running_service


def test_each_robot_is_where_its_own_feedback_puts_it_and_holds_what_it_grasped(kb: KnowledgeBase) -> None:
    assert [r.name for r in kb.robots().robots] == [ROBOT_NAME]
    kb.update(m.Moved("Table0"), "r1")
    kb.update(m.Grasped("MilkBox0"), "r1")
    kb.update(m.Moved("Sofa0"), "r2")
    robots = {r.name: r for r in kb.robots().robots}
    assert robots["r1"] == m.RobotState("r1", "Table0", ["MilkBox0"], [])
    assert robots["r2"] == m.RobotState("r2", "Sofa0", [], [])
    assert robots[ROBOT_NAME].at == "home" and not robots[ROBOT_NAME].holding
    kb.update(m.OnTray("MilkBox0"), "r1")
    robots = {r.name: r for r in kb.robots().robots}
    assert robots["r1"].holding == [] and robots["r1"].tray == ["MilkBox0"]
    kb.update(m.Delivered("MilkBox0"), "r1")
    assert {r.name: r for r in kb.robots().robots}["r1"].tray == []
    assert kb.location_of("MilkBox0").status == "delivered"


def test_a_robot_named_like_something_of_the_map_is_refused_and_nothing_changes(kb: KnowledgeBase) -> None:
    before = kb.version
    for bad in ("Table0", "no spaces"):
        with pytest.raises(DomainError):
            kb.update(m.Moved("Sofa0"), bad)
    assert kb.version == before and [r.name for r in kb.robots().robots] == [ROBOT_NAME]


def test_one_robots_reset_keeps_the_others_where_they_are_and_what_they_hold(kb: KnowledgeBase) -> None:
    kb.update(m.Moved("Table0"), "r2")
    kb.update(m.Grasped("MilkBox0"), "r2")
    kb.update(m.Moved("Sofa0"), "r1")
    kb.reset(m.Reset("ipa-kitchen", robot="r1"))  # r1's task starts afresh
    robots = {r.name: r for r in kb.robots().robots}
    assert robots["r2"] == m.RobotState("r2", "Table0", ["MilkBox0"], []) and "r1" not in robots
    assert kb.location_of("MilkBox0").status == "grasped" and robots[ROBOT_NAME].at == "home"
    kb.reset(m.Reset("milan-home"))  # another map: r2 is nowhere on it and holds none of its objects
    assert {r.name: r for r in kb.robots().robots}["r2"] == m.RobotState("r2")


def test_a_robot_may_not_reserve_a_region_within_the_margin_of_anothers(kb: KnowledgeBase) -> None:
    square = Outline([Point2(0.0, 0.0), Point2(1.0, 0.0), Point2(1.0, 1.0), Point2(0.0, 1.0)])
    kb.update(m.Reserve([square], 0.9), "r2")
    before = kb.version
    near = Outline([Point2(p.x + 1.5, p.y) for p in square.points])  # 0.5 m off: inside r2's margin
    with pytest.raises(DomainError) as taken:
        kb.update(m.Reserve([near], 0.9), "r1")
    assert taken.value.code == "unavailable" and "r2" in str(taken.value) and kb.version == before
    far = Outline([Point2(p.x + 2.0, p.y) for p in square.points])
    kb.update(m.Reserve([far], 0.9), "r1")
    kb.reset(m.Reset("ipa-kitchen", robot="r1"))  # r1 starts afresh; r2 is still heading for its region
    robots = {r.name: r for r in kb.robots().robots}
    assert robots["r2"].reserved == [square] and robots["r2"].margin == 0.9 and "r1" not in robots
    kb.update(m.Reserve([]), "r2")  # r2 is done there
    assert {r.name: r for r in kb.robots().robots}["r2"].reserved == []


def test_a_reserved_outline_that_is_no_polygon_is_refused_naming_the_robot(kb: KnowledgeBase) -> None:
    before = kb.version
    with pytest.raises(BadOutline, match="robot r1 reserves: outline 1 of 1 is no polygon"):
        kb.update(m.Reserve([Outline([Point2(0.0, 0.0), Point2(1.0, 1.0)])], 0.9), "r1")
    assert kb.version == before


def test_robots_over_the_service(tmp_path: Path) -> None:
    with running_router() as endpoint, running_service("kb", build, endpoint, options={"store": str(tmp_path / "store")}), \
            rpc_client(endpoint) as client:
        client.call("kb", "reset", m.Reset("salford-house"), m.ResetReply)
        client.call("kb", "update", m.UpdateRequest(m.Moved("order"), robot="r2"), m.UpdateReply)
        got = client.call("kb", "robots", m.RobotsRequest(), m.RobotsReply)
        assert [(r.name, r.at) for r in got.robots] == [(ROBOT_NAME, "home"), ("r2", "order")]


def test_where_a_robot_stands_is_replaced_by_its_next_drive_and_kept_over_anothers_reset(kb: KnowledgeBase) -> None:
    kb.update(m.Stands(1.0, 2.0), "r2")
    kb.update(m.Stands(1.5, -0.5), "r2")
    kb.update(m.Stands(0.0, 0.0), "r1")
    assert {r.name: r.stands for r in kb.robots().robots if r.name != ROBOT_NAME} == {"r1": Point2(0.0, 0.0), "r2": Point2(1.5, -0.5)}
    with pytest.raises(DomainError, match="finite"):
        kb.update(m.Stands(float("nan"), 0.0), "r1")
    kb.reset(m.Reset("ipa-kitchen", robot="r1"))
    assert {r.name: r.stands for r in kb.robots().robots if r.name != ROBOT_NAME} == {"r2": Point2(1.5, -0.5)}
    kb.reset(m.Reset("milan-home"))  # another map: where r2 stood on the kitchen's means nothing there
    assert {r.name: r for r in kb.robots().robots}["r2"].stands is None
