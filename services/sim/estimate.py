"""How long a fetch would take a robot, in simulated seconds, before it starts: its drive to within reach of the
object and on into the user region, both planned on the navigation grid (no turns), plus the handling every robot
needs alike. A fleet's dispatcher gives a task to the robot that would finish it first (shared/dispatch.py)."""

from __future__ import annotations

import math

import shapely

from services.sim.errors import SimFailure
from services.sim.navigation import NavMap
from services.sim.simulation import Simulation
from services.sim.timing import TimeModel
from shared.hand_over import HAND_OVER_RADIUS
from shared.messages import sim as m
from shared.profile import UnreachableAltitude, load_profile

Spot = tuple[float, float]


def travel_s(nav: NavMap, time: TimeModel, start: Spot, to: Spot, within: float) -> tuple[float, Spot]:
    """Sim seconds to drive from `start` to within `within` of `to` on the grid path, and where it ends; inf (and
    `start`) if there is no way."""
    try:
        path = nav.into_region(start, shapely.Point(to).buffer(within))
    except SimFailure:
        return math.inf, start
    return time.travel(path.length, 0.0, False), path.points[-1]


def handling_s(time: TimeModel) -> float:
    """The part of a fetch every robot spends alike: localise twice, detect, plan the grasp, close, tray, hand over."""
    return 2 * time.localise_s + time.detect_s + time.plan_s + time.close_s + time.tray_s + time.deliver_s


def fetch_s(nav: NavMap, time: TimeModel, start: Spot, obj: Spot, reach: float, user: Spot, hand_over: float) -> float:
    """Sim seconds of a whole fetch from `start`: to within `reach` of the object, the handling, and on to within
    `hand_over` of the user; inf if either drive has no way."""
    to_obj, there = travel_s(nav, time, start, obj, reach)
    return to_obj + handling_s(time) + travel_s(nav, time, there, user, hand_over)[0]


def estimate(sim: Simulation, req: m.EstimateRequest) -> m.EstimateReply:
    """The `estimate` method: a fetch's seconds for this simulator's robot, from `req.start` or where it is."""
    nav, env, here = sim.planning()  # the grid search after it is the robot's own, outside the world's lock
    try:
        user = env.place(req.user)
        reach = load_profile(req.profile).layer_at(req.obj.z).r_c
    except UnreachableAltitude:
        return m.EstimateReply(None)
    except (KeyError, ValueError) as exc:
        raise SimFailure("bad_request", str(exc).strip('"')) from exc
    start = (req.start.x, req.start.y) if req.start is not None else (here.x, here.y)
    seconds = fetch_s(nav, sim.time, start, (req.obj.x, req.obj.y), reach, (user.x, user.y), HAND_OVER_RADIUS)
    return m.EstimateReply(seconds if math.isfinite(seconds) else None)
