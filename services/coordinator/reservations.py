"""A fleet robot's reserved regions, shared through the KB: before grounding its grasp, a robot asks where the
others are heading (kb/robots) and grounds with those regions as obstacles; the region it gets it then reserves
(kb/update, Reserve), which the KB refuses while it comes too near another's (two coordinators grounding at once:
it grounds again with the newcomer's region); at the task's end it releases it."""

from __future__ import annotations

import logging
from collections.abc import Callable

from shared.messages import kb
from shared.messages.grounding import GraspReply, MultiPolygon, Reserved
from shared.rpc import Client, RpcError

MARGIN_M = 0.95
"""What a base centre keeps from another robot's reserved region: two bases of the simulated robot's 0.3 m radius
and the 0.35 m the fleet keeps between bodies (services/sim/fleet.py)."""
GROUND_TRIES = 3
"""How often a grounding whose region another robot took meanwhile is made again."""
KB_TIMEOUT_S = 10.0
log = logging.getLogger(__name__)


class Reservations:
    """Robot `robot`'s reservations, through the KB."""

    def __init__(self, client: Client, robot: str) -> None:
        self.client = client
        self.robot = robot

    def others(self) -> list[Reserved]:
        """The regions the other robots are heading for."""
        robots = self.client.call("kb", "robots", kb.RobotsRequest(), kb.RobotsReply, KB_TIMEOUT_S).robots
        return [Reserved(r.name, r.reserved, r.margin or MARGIN_M) for r in robots if r.reserved and r.name != self.robot]

    def ground(self, ground: Callable[[list[Reserved]], GraspReply]) -> GraspReply:
        """Ground (`ground` given the others' regions) and reserve the region got; when another robot reserved a
        region too near it meanwhile, ground again with that one (up to GROUND_TRIES)."""
        attempt = 1
        while True:
            reply = ground(self.others())
            try:
                self.hold(reply.region)
                return reply
            except RpcError as exc:
                if exc.code != "unavailable" or attempt >= GROUND_TRIES:
                    raise
            attempt += 1

    def hold(self, region: MultiPolygon) -> None:
        """Reserve every part of `region` (the base may end in any), by its outer ring; RpcError unavailable if
        it is taken."""
        parts = [part.rings[0].points[:-1] for part in region.polygons]
        self.client.call("kb", "update", kb.UpdateRequest(kb.Reserve(parts, MARGIN_M), self.robot), kb.UpdateReply, KB_TIMEOUT_S)

    def release(self) -> None:
        """Reserve nothing any more (the task ended); a KB that does not answer is logged, the next grounding
        of this robot replaces the region anyway."""
        try:
            self.client.call("kb", "update", kb.UpdateRequest(kb.Reserve([]), self.robot), kb.UpdateReply, KB_TIMEOUT_S)
        except RpcError as exc:
            log.warning("robot %s: its reserved region was not released: %s", self.robot, exc)
