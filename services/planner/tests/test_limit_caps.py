"""A request's planning limits are capped by the service's configuration, and must be positive."""

from __future__ import annotations

import pytest

from services.planner.search import Limits
from services.planner.service import PlannerOptions, capped
from shared.rpc import RpcError


def test_a_request_cannot_ask_for_more_than_the_service_allows() -> None:
    caps = PlannerOptions(max_time_s=30.0, max_memory_mb=2048.0)
    assert capped(1e5, 1e5, caps) == Limits(30.0, 2048.0)
    assert capped(1.0, 256.0, caps) == Limits(1.0, 256.0)


@pytest.mark.parametrize("time_s, memory_mb", [(0.0, 256.0), (-1.0, 256.0), (1.0, -5.0)])
def test_limits_that_are_not_positive_are_bad_requests(time_s: float, memory_mb: float) -> None:
    with pytest.raises(RpcError) as err:
        capped(time_s, memory_mb, PlannerOptions())
    assert err.value.code == "bad_request"
