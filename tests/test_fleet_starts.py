"""Two fleet robots of one live world (`srs up --robots r1,r2`) started at the same instant for two objects side by
side on a small table (ipa-kitchen's Table0): the first to reserve leaves the second only a compromise next to the
table (where its goal once collided with the table and the fetch failed), so the second waits, holding nothing,
until the first has moved on, then grounds again. Both fetches succeed, round after round, and neither heads for
a compromise another robot's reservation forced on it; each lets its spot by the user go once it has handed over,
before it parks."""

from __future__ import annotations

import msgspec
import pytest

from shared.environment import Scenario, load_environment
from shared.geometry import Pose2D
from shared.messages.coordinator import StartReply, StartRequest, TaskRequest, TaskStatus
from shared.messages.grounding import RESERVED_BY, GraspReply
from shared.rpc import Client
from shared.testing import free_port, rpc_client, stop_process, until
from tests.test_fleet import ROBOTS, SERVER_SIDE, _alive, handed_over_then_released
from tests.test_fleet_world import paced_fleet

ROUNDS = 3
KITCHEN = load_environment("ipa-kitchen")
MILK = next(o for o in KITCHEN.objects if o.name == "MilkBox0")
OTHER = msgspec.structs.replace(MILK, name="MilkBox9", x=MILK.x + 0.25)  # beside it, by the same edge of Table0
SIDE_BY_SIDE = Scenario("two-milks-on-table0", KITCHEN.name, Pose2D(0.0, 0.0, 0.0), [MILK, OTHER], belief=[MILK, OTHER])
FETCHES = {"r1": MILK.name, "r2": OTHER.name}
PATIENCE_S = 900.0
"""Longer than the other robot's whole fetch takes on a loaded machine (the 120 s default ran out at a load of 18,
and the robot then took the compromise this test says it waits out)."""


@pytest.mark.timeout(1500)  # six fetches in one paced world on a shared machine
def test_two_fetches_started_at_once_by_one_table_both_succeed_round_after_round(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = paced_fleet(tmp_path, endpoint)
    try:
        wanted = SERVER_SIDE | {f"{s}/{r}" for s in ("sim", "coordinator") for r in ROBOTS}
        until(lambda: _alive(endpoint) >= wanted, 300, "both robots' services", every=1.0)
        waits = []
        with rpc_client(endpoint) as client:
            for round_ in range(ROUNDS):
                tasks = {r: client.call(f"coordinator/{r}", "start", StartRequest(obj, inline=SIDE_BY_SIDE,
                                                                                crowd_patience_s=PATIENCE_S), StartReply).task_id
                         for r, obj in FETCHES.items()}  # back to back: both ground before either reserves
                for r, task in tasks.items():
                    status = _status(client, r, task)
                    result = status.result
                    assert result is not None and result.outcome == "succeeded", (round_, r, status)
                    assert result.groundings and not any(_compromise(g) for g in result.groundings), (round_, r, [(g.branch, g.bounded_by) for g in result.groundings])
                    waits += [s.detail for s in status.steps if s.call == "fleet.wait"]
                    handed_over_then_released(status)
        assert any(f"robots {r} left only a compromise" in w for w in waits for r in ROBOTS), waits  # the case came up
    finally:
        stop_process(up, timeout=60)


def _status(client: Client, robot: str, task: str) -> TaskStatus:
    """The task's status once it has a result."""
    return until(lambda: (s := client.call(f"coordinator/{robot}", "status", TaskRequest(task), TaskStatus, timeout=30)).result and s,
                 600, f"{robot}'s fetch")


def _compromise(reply: GraspReply) -> bool:
    """p* below R(L) (branch 2) where another robot's reserved region bounds the region: what the wait is for. A robot
    whose body bounds it while it stands at a scan pose is not waited for (a drive to a scan pose reserves nothing, so
    the robot cannot be told from one standing idle): that compromise does come up, in some rounds, and is allowed."""
    return reply.branch == 2 and any(b.startswith(RESERVED_BY) for b in reply.bounded_by)
