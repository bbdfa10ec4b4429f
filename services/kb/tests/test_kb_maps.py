"""reset(map) loads every shipped map faithfully; reads answer from it; the third home covers all height layers."""

from __future__ import annotations

from pathlib import Path

import pytest
from msgspec.structs import replace

from services.kb.knowledge_base import KnowledgeBase
from shared.environment import environment_names, load_environment, load_scenario
from shared.errors import DomainError
from shared.messages.kb import Reset


@pytest.mark.parametrize("name", environment_names())
def test_reset_loads_the_map_as_its_json_says(kb: KnowledgeBase, name: str) -> None:
    env = load_environment(name)
    reply = kb.reset(Reset(name))
    assert (reply.map, reply.furniture, reply.objects) == (name, len(env.furniture), len(env.objects))
    info = kb.spatial_info_of()
    assert info.map == name
    assert info.furniture == sorted(env.furniture, key=lambda f: f.name)
    assert info.walls == env.walls and info.cylinders == env.cylinders
    assert kb.places().places == sorted(env.places, key=lambda p: p.name)
    assert kb.places().robot_at == "home"
    for obj in env.objects:
        loc = kb.location_of(obj.name)
        assert (loc.parent, loc.cls, loc.status, loc.detected) == (obj.parent, obj.cls, "on_workspace", False)
        expected = env.location(obj.name)
        assert (loc.location.x, loc.location.y) == (expected.x, expected.y)
        assert loc.location.z == pytest.approx(expected.z, abs=1e-9)
    assert [o.name for o in kb.objects().objects] == sorted(o.name for o in env.objects)


def test_reset_replaces_the_previous_map(kb: KnowledgeBase) -> None:
    kb.reset(Reset("milan-home"))
    with pytest.raises(DomainError) as err:
        kb.location_of("MilkBox0")
    assert err.value.code == "not_found" and "Medicine0" in err.value.message
    assert "Table0" not in [f.name for f in kb.spatial_info_of().furniture]


def test_reset_takes_the_scenario_belief(kb: KnowledgeBase) -> None:
    scenario = load_scenario("exp1")
    kb.reset(Reset(scenario.env, objects=scenario.belief))
    loc = kb.location_of("MilkBox0")
    assert loc.parent == "Dishwasher0"
    assert (loc.location.x, loc.location.y) == (-2.95, 0.2)
    assert loc.location.z == pytest.approx(0.95)


_MILK = load_scenario("exp1").belief[0]


@pytest.mark.parametrize("request_", [
    Reset("no-such-home"),
    Reset("ipa-kitchen", objects=[replace(_MILK, parent="Nowhere")]),
    Reset("ipa-kitchen", objects=[replace(_MILK, cls="Piano")]),
    Reset("ipa-kitchen", objects=[replace(_MILK, name="Table0")]),
    Reset("ipa-kitchen", objects=[replace(_MILK, name="Milk Box")]),
])
def test_reset_refuses_bad_maps_and_keeps_the_old_one(kb: KnowledgeBase, request_: Reset) -> None:
    before = kb.version
    with pytest.raises(DomainError) as err:
        kb.reset(request_)
    assert err.value.code == "bad_request"
    assert kb.version == before and kb.spatial_info_of().map == "ipa-kitchen"
    assert kb.location_of("MilkBox0").parent == "Table0"


def test_spatial_info_of_one_piece_and_unknown_piece(kb: KnowledgeBase) -> None:
    assert [f.name for f in kb.spatial_info_of("Dishwasher0").furniture] == ["Dishwasher0"]
    assert kb.spatial_info_of("Dishwasher0").furniture[0].h == 0.85
    with pytest.raises(DomainError) as err:
        kb.spatial_info_of("Piano0")
    assert err.value.code == "not_found" and "Dishwasher0" in err.value.message


def test_fresh_kb_is_empty_and_says_so(tmp_path: Path) -> None:
    fresh = KnowledgeBase(tmp_path / "fresh")
    try:
        assert fresh.is_empty()
        with pytest.raises(DomainError) as err:
            fresh.objects()
        assert err.value.code == "unavailable"
    finally:
        fresh.close()


def test_third_home_has_rooms_of_furniture_and_objects_in_every_layer(kb: KnowledgeBase) -> None:
    kb.reset(Reset("salford-house"))
    assert len(kb.spatial_info_of().furniture) >= 12
    objects = kb.objects().objects
    assert len({o.cls for o in objects}) >= 4
    zs = [o.location.z for o in objects]
    assert any(0.75 <= z < 0.85 for z in zs), "lower-middle layer"
    assert any(0.85 <= z < 1.10 for z in zs), "higher-middle layer"
    assert any(z < 0.75 for z in zs) and any(z >= 1.10 for z in zs), "unreachable layers"
