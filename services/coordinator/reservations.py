"""A fleet robot's reserved regions, shared through the KB: before grounding its grasp, a robot asks where the
others are heading and where they stand (kb/robots) and grounds with those regions and bodies as obstacles; it
tells the KB where it stands after each of its own drives. The region it gets it then reserves
(kb/update, Reserve), which the KB refuses while it comes too near another's (two coordinators grounding at once:
it grounds again with the newcomer's region); at the task's end it releases it. When the regions the others are
heading for leave it only a compromise (p* below R(L), bounded by their regions: next to the furniture, say), it
waits, holding nothing, for them to move on and grounds again, up to its patience (the task's configuration). The region
round the user it hands over in is shared out the same way: the part the others' regions leave it, reserved before it drives there."""

from __future__ import annotations

import logging
from collections.abc import Callable

import msgspec
import shapely

from shared.fleet_margin import margin
from shared.geometry import Outline, Point2
from shared.messages import kb
from shared.messages.grounding import RESERVED_BY, STANDING_ROBOT, GraspReply, GraspRequest, MultiPolygon, Reserved, Standing
from shared.outlines import outlines_region
from shared.profile import load_profile
from shared.rpc import Client, RpcError

GROUND_TRIES = 3
"""How often a grounding whose region another robot took meanwhile is made again."""
KB_TIMEOUT_S = 10.0
GRASP_ROOM_WAIT_S = 1.0
"""How long a robot the others' regions leave only a compromise waits before it looks at the KB again."""
SPOT_M = 0.02
"""The side of the square a robot arrived to hand over reserves round its base centre (as the bench's 1 cm disc)."""
MIN_ROOM_M2 = 0.01
"""A part of the hand-over region smaller than this is no room to stand in (the bench's rule)."""
log = logging.getLogger(__name__)


class Reservations:
    """Robot `robot`'s reservations, through the KB."""

    def __init__(self, client: Client, robot: str, patience_s: float) -> None:
        self.client = client
        self.robot = robot
        self.patience_s = patience_s
        """How long, in all, it waits for the others' regions to leave more than a compromise before taking it."""

    def others(self, request: GraspRequest, keep: float) -> GraspRequest:
        """`request` with the regions the other robots are heading for (each with the margin its robot keeps, `keep`
        if none) and where they stand (keeping `keep`) as obstacles."""
        robots = [r for r in self.client.call("kb", "robots", kb.RobotsRequest(), kb.RobotsReply, KB_TIMEOUT_S).robots if r.name != self.robot]
        reserved = [Reserved(r.name, r.reserved, r.margin or keep) for r in robots if r.reserved]
        standing = [Standing(r.name, r.stands.x, r.stands.y, keep) for r in robots if r.stands is not None]
        return msgspec.structs.replace(request, reserved=reserved, standing=standing)

    def stands(self, x: float, y: float) -> None:
        """Tell the KB where the robot's base stands now (after a drive), for the others' groundings; a KB that does
        not answer is logged (the next drive tells it again)."""
        try:
            self.client.call("kb", "update", kb.UpdateRequest(kb.Stands(x, y), self.robot), kb.UpdateReply, KB_TIMEOUT_S)
        except RpcError as exc:
            log.warning("robot %s: the KB was not told where it stands: %s", self.robot, exc)

    def ground(self, request: GraspRequest, ground: Callable[[GraspRequest], GraspReply],
               pause: Callable[[float], None], note: Callable[[str], None]) -> GraspReply:
        """Ground `request` (by `ground`) with the others' regions and bodies as obstacles and reserve the region got; when
        another robot reserved a region too near it meanwhile, ground again with that one (up to GROUND_TRIES).
        When their regions leave only a compromise, wait (by `pause`, which raises if the task is stopped) for them
        to change and ground again, up to its patience, and `note` the wait. The margin kept is two bases of the request's
        profile and the fleet's clearance (the KB does not know the others' profiles)."""
        keep = margin(load_profile(request.profile), load_profile(request.profile))
        attempt, waited = 1, 0.0
        while True:
            asked = self.others(request, keep)
            reply = ground(asked)
            if movers := crowded_by(reply, asked):
                why = f"robots {', '.join(movers)} left only a compromise by {', '.join(reply.bounded_by)} (c = {reply.c:.2f} < R(L) = {reply.RL:.2f})"
                self.release()  # holding nothing meanwhile, so that the others never wait for it in turn
                began = waited
                while crowded_by(reply, asked) and waited < self.patience_s:
                    pause(GRASP_ROOM_WAIT_S)
                    waited += GRASP_ROOM_WAIT_S
                    fresh = self.others(request, keep)
                    if (fresh.reserved, fresh.standing) != (asked.reserved, asked.standing):
                        asked, reply = fresh, ground(fresh)
                note(f"waited {waited - began:.0f} s: {why}" + ("" if not crowded_by(reply, asked) else "; took it at the patience's end"))
            try:
                self.hold(reply.region, keep)
                return reply
            except RpcError as exc:
                if exc.code != "unavailable" or attempt >= GROUND_TRIES:
                    raise
            attempt += 1

    def hold(self, region: MultiPolygon, keep: float) -> None:
        """Reserve every part of `region` (the base may end in any), by its outer ring, keeping `keep` from the
        others'; RpcError unavailable if it is taken."""
        self._reserve(region.outlines(), keep)

    def _reserve(self, parts: list[Outline], keep: float) -> None:
        self.client.call("kb", "update", kb.UpdateRequest(kb.Reserve(parts, keep), self.robot), kb.UpdateReply, KB_TIMEOUT_S)

    def hand_over(self, room: shapely.Polygon, profile: str) -> shapely.Polygon | None:
        """The largest part of `room` (the region round the user) that keeps the margin from the regions the other
        robots reserved, now reserved for this robot (replacing its grasp region); None when they leave no part
        or another robot took it meanwhile (ask again later)."""
        keep = margin(load_profile(profile), load_profile(profile))
        robots = self.client.call("kb", "robots", kb.RobotsRequest(), kb.RobotsReply, KB_TIMEOUT_S).robots
        for r in robots:
            if r.reserved and r.name != self.robot:
                theirs = outlines_region(r.reserved)
                room = room.difference(theirs.buffer(max(keep, r.margin)))
        parts = [p for p in shapely.get_parts(room) if isinstance(p, shapely.Polygon) and p.area >= MIN_ROOM_M2]
        if not parts:
            return None
        part = max(parts, key=lambda p: p.area)
        try:
            self._reserve([Outline(Point2.of(part.exterior.coords[:-1]))], keep)
        except RpcError as exc:
            if exc.code != "unavailable":
                raise
            return None
        return part

    def hold_spot(self, x: float, y: float, profile: str) -> str:
        """Reserve only the spot at (x, y), SPOT_M across: where the base stands to hand over (the rest of the room
        is free for the others again), or the parking place it heads for (the others see it is on its way, not
        standing where it last stopped). The KB's error, "" if none (a KB that does not answer is logged)."""
        spot = [Point2(x + SPOT_M / 2 * dx, y + SPOT_M / 2 * dy) for dx, dy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
        try:
            self._reserve([Outline(spot)], margin(load_profile(profile), load_profile(profile)))
        except RpcError as exc:
            log.warning("robot %s: its reservation was not narrowed to where it stands: %s", self.robot, exc)
            return exc.message
        return ""

    def release(self) -> str:
        """Reserve nothing any more (handed over, or the task ended); the KB's error, "" if none (a KB that does not
        answer is logged, the next grounding of this robot replaces the region anyway)."""
        try:
            self.client.call("kb", "update", kb.UpdateRequest(kb.Reserve([]), self.robot), kb.UpdateReply, KB_TIMEOUT_S)
        except RpcError as exc:
            log.warning("robot %s: its reserved region was not released: %s", self.robot, exc)
            return exc.message
        return ""


def crowded_by(reply: GraspReply, asked: GraspRequest) -> list[str]:
    """The robots that bound `reply` to a compromise (p* below R(L), branch 2) and will move on: those whose reserved
    region bounds it, or whose body does while they are heading elsewhere (`asked`'s reserved regions; each releases
    its region once it is done there). A robot standing idle is no reason to wait."""
    if reply.branch != 2:
        return []
    heading = {r.robot for r in asked.reserved}
    return sorted({b.removeprefix(RESERVED_BY) for b in reply.bounded_by if b.startswith(RESERVED_BY)}
                  | {b.removeprefix(STANDING_ROBOT) for b in reply.bounded_by if b.startswith(STANDING_ROBOT) and b.removeprefix(STANDING_ROBOT) in heading})
