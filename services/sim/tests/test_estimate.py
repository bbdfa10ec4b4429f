"""A dispatcher's estimate of a fetch: longer from further away, the handling alike from anywhere, None where the
robot cannot reach the object's altitude, and a one-line refusal for a place the map lacks."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from services.sim.errors import SimFailure
from services.sim.estimate import estimate, handling_s
from services.sim.simulation import Simulation
from shared.environment import load_environment
from shared.geometry import Point2, Point3D
from shared.messages import sim as m


@pytest.fixture(scope="module")
def sim() -> Iterator[Simulation]:
    s = Simulation()
    s.reset(m.ResetRequest("exp2"))
    yield s
    s.close()


def test_a_fetch_from_further_takes_longer_and_never_less_than_its_handling(sim: Simulation) -> None:
    env = load_environment("ipa-kitchen")  # exp2's map
    milk = next(o for o in env.objects if o.name == "MilkBox0")
    obj = Point3D(milk.x, milk.y, env.piece(milk.parent).h + milk.h / 2)
    user = env.place("order")
    near = estimate(sim, m.EstimateRequest(obj, start=Point2(milk.x + 0.9, milk.y))).seconds
    far = estimate(sim, m.EstimateRequest(obj, start=Point2(user.x, user.y))).seconds
    assert near is not None and far is not None and handling_s(sim.time) < near < far
    assert estimate(sim, m.EstimateRequest(Point3D(obj.x, obj.y, 5.0))).seconds is None  # above any layer
    with pytest.raises(SimFailure, match="no place"):
        estimate(sim, m.EstimateRequest(obj, user="garage"))
