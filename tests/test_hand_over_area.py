"""One hand-over area for the live coordinator and the fleet bench (shared/hand_over.py), and its reasons hold: it
lies inside the simulator's reach to the user, and a robot handing over on its rim leaves the next robot room to
hand over beside it (the live area used to be 0.5 m across against the bench's 0.8 m: robots took turns)."""

from __future__ import annotations

import shapely

from services.coordinator.generic_states import hand_over_room
from services.coordinator.reservations import MIN_ROOM_M2, SPOT_M
from services.sim.simulation import DELIVER_RANGE
from shared.environment import load_environment
from shared.fleet_margin import margin
from shared.hand_over import HAND_OVER_RADIUS
from shared.profile import load_profile, profile_names

USER = load_environment("ipa-kitchen").place("order")


def test_the_coordinators_hand_over_room_is_the_shared_area_inside_the_simulators_reach() -> None:
    room = shapely.Polygon(hand_over_room(USER))
    assert room.within(shapely.Point(USER.x, USER.y).buffer(DELIVER_RANGE - 0.1))  # room for the execution error
    assert room.hausdorff_distance(shapely.Point(USER.x, USER.y).buffer(HAND_OVER_RADIUS)) < 0.02 * HAND_OVER_RADIUS


def test_a_robot_handing_over_on_the_rim_leaves_room_for_another() -> None:
    for name in profile_names():
        keep = margin(load_profile(name), load_profile(name))
        room = shapely.Polygon(hand_over_room(USER))
        first = shapely.Point(USER.x + HAND_OVER_RADIUS, USER.y).buffer(SPOT_M / 2)  # where the first stopped: its spot
        left = room.difference(first.buffer(keep))
        assert left.area > 50 * MIN_ROOM_M2, (name, left.area)  # the next one reserves a part of that and hands over
