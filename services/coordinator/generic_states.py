"""The generic-state layer: one state per call to a service (sim, KB, grounding, planner). Each asks through
the task's Link (gated by the monitor, abandoned on pre-emption, logged as a step), keeps what the next states
need in userdata and what the result reports in the journal's findings."""

from __future__ import annotations

import abc
import functools
import logging
import math
from collections.abc import Callable, Iterable
from typing import Generic, TypeVar

import msgspec
from shapely.geometry import MultiPolygon, Polygon

from services.coordinator.calls import Link, Preempted
from services.coordinator.outcomes import (
    BLOCKED,
    FAILED,
    FAILED_GRASPS,
    FOUND,
    GRASP_ATTEMPTS,
    IN_THE_WAY,
    NOT_SEEN,
    PARKING,
    REACHABLE,
    SIGHTINGS,
    SUCCEEDED,
    UNREACHABLE,
)
from services.coordinator.statemachine import PREEMPTED, Context, State, UserDataView
from shared.environment import Place
from shared.errors import DomainError
from shared.geometry import Box, Point2, Point3D, Pose2D, mean_point
from shared.hand_over import HAND_OVER_RADIUS
from shared.messages import grounding as g
from shared.messages import kb, sim
from shared.messages import planner as pl
from shared.messages.coordinator import Approach, StartRequest
from shared.profile import load_profile
from shared.region_goal import region_goal
from shared.rpc import RpcError

PEOPLE_WAIT_S = 10.0
"""How long a drive into the grasp region waits for people in the region or the way before the task grounds
again around them (at most the task's people patience)."""
WATCHED_REGROUNDINGS = 3
"""A drive into the grasp region ends as soon as a person comes into the region or the way, to ground again around
them (issue 15 §3), until people have made the task ground again this often; after that it waits for them."""
HANDOVER_WAIT_S = 120.0
"""How long a fleet robot's drive to the user waits for whoever stands in its way: another robot handing over there
leaves for its parking place once it has (Park)."""
BASE_SPEED = 0.3
STARTUP_S = 4.0
"""The base's speed (m/s) and start-up (s), to tell the grounding when the robot will arrive where people walk."""
CLUTTER_REACH = 0.35
SAME_SURFACE = 0.15
"""Other objects seen within CLUTTER_REACH (m) of the object, their centres within SAME_SURFACE (m) of its altitude,
are clutter on its surface for the grounding (docs/clutter.md)."""

log = logging.getLogger(__name__)


def error_budget(config: StartRequest, seen: Point3D | None, per_type: bool) -> tuple[float, float]:
    """The task's e_nav and e_obj, scaled down together to the error budget of the profile's layer at the detected
    altitude (shared.profile.Layer.error_budget, as the fetch benchmark grounds), so that large sensor errors make
    the reach re-check and re-grounding work harder rather than refuse the grounding; as they are without a
    detection or a reachable layer (the grounding then says why)."""
    e = config.e_nav + config.e_obj
    if seen is None or e <= 0.0:
        return config.e_nav, config.e_obj
    try:
        k = load_profile(config.profile).layer_at(seen.z).error_budget(e, per_type) / e
    except DomainError:
        return config.e_nav, config.e_obj
    return config.e_nav * k, config.e_obj * k


def fmt_pose(p: Pose2D) -> str:
    """A pose as the user reads it: (x, y, yaw°)."""
    return f"({p.x:.2f}, {p.y:.2f}, {p.yaw:.0f}°)"


Req = TypeVar("Req", bound=msgspec.Struct)
Rep = TypeVar("Rep", bound=msgspec.Struct)


class CallState(State, Generic[Req, Rep]):
    """One call to `service.method` with a `Req` that answers a `Rep`: subclasses say what to ask, and what to keep
    from the reply."""

    service = ""
    method = ""
    reply_type: type[Rep]

    def __init__(self, link: Link, outcomes: Iterable[str] = (SUCCEEDED, FAILED), input_keys: Iterable[str] = (),
                 output_keys: Iterable[str] = ()) -> None:
        """Declare the state's outcomes and keys; `link` carries the call."""
        super().__init__(outcomes, input_keys, output_keys)
        self.link = link

    @abc.abstractmethod
    def request(self, ud: UserDataView) -> Req:
        """The request to send, from userdata and the state's own settings."""

    @abc.abstractmethod
    def detail(self, request: Req) -> str:
        """What the call is for, in a few words for the user."""

    def keep(self, ud: UserDataView, reply: Rep) -> str:
        """Store what the reply brings; return the outcome."""
        return SUCCEEDED

    def refused(self, error: RpcError) -> str:
        """The outcome when the service answers with an error."""
        return FAILED

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Make the call; preempted, refused or kept."""
        request = self.request(ud)
        try:
            reply = self.link.call(ctx, self.service, self.method, request, self.reply_type, self.detail(request))
        except Preempted:
            return PREEMPTED
        except RpcError as exc:
            return self.refused(exc)
        return self.keep(ud, reply)


class Reset(CallState[msgspec.Struct, msgspec.Struct]):
    """Reset a service for the task's scenario: the simulator (the truth) or the KB (the belief)."""

    method = "reset"

    def __init__(self, link: Link, service: str, reset: msgspec.Struct, reply_type: type, what: str) -> None:
        super().__init__(link)
        self.service, self.reset, self.reply_type, self.what = service, reset, reply_type, what

    def request(self, ud: UserDataView) -> msgspec.Struct:
        return self.reset

    def detail(self, request: msgspec.Struct) -> str:
        return f"reset the {self.service} to {self.what}"


class Plan(CallState[pl.PlanRequest, pl.PlanReply]):
    """Ask the planner for the fetch plan from the KB's current facts."""

    service, method, reply_type = "planner", "plan", pl.PlanReply

    def __init__(self, link: Link, obj: str) -> None:
        super().__init__(link, output_keys=("plan",))
        self.obj = obj

    def request(self, ud: UserDataView) -> pl.PlanRequest:
        return pl.PlanRequest("fetch", self.obj)

    def detail(self, request: pl.PlanRequest) -> str:
        return f"plan fetch({request.obj})"

    def keep(self, ud: UserDataView, reply: pl.PlanReply) -> str:
        ud["plan"] = reply
        return SUCCEEDED


class Localise(CallState[sim.LocaliseRequest, sim.LocaliseReply]):
    """Ask where the base is (getRBP of Fig. 4.9)."""

    service, method, reply_type = "sim", "localise", sim.LocaliseReply

    def __init__(self, link: Link) -> None:
        super().__init__(link, output_keys=("robot",))

    def request(self, ud: UserDataView) -> sim.LocaliseRequest:
        return sim.LocaliseRequest()

    def detail(self, request: sim.LocaliseRequest) -> str:
        return "localise the base"

    def keep(self, ud: UserDataView, reply: sim.LocaliseReply) -> str:
        ud["robot"] = reply.pose
        return SUCCEEDED


class GroundScan(CallState[g.ScanRequest, g.ScanReply]):
    """ground(near, base_poses(search(workspace_of(Obj)))): the poses to scan `workspace` from."""

    service, method, reply_type = "grounding-scan", "ground", g.ScanReply

    def __init__(self, link: Link, obj: str, workspace: str, profile: str) -> None:
        super().__init__(link, input_keys=("robot",), output_keys=("scan_poses",))
        self.obj, self.workspace, self.profile = obj, workspace, profile

    def request(self, ud: UserDataView) -> g.ScanRequest:
        return g.ScanRequest(ud["robot"], object_id=self.obj, workspace=self.workspace, profile=self.profile)

    def detail(self, request: g.ScanRequest) -> str:
        return f"ground(near, base_poses(search({request.workspace or 'workspace_of(' + self.obj + ')'})))"

    def keep(self, ud: UserDataView, reply: g.ScanReply) -> str:
        self.link.journal.findings.workspaces.append(reply.workspace)
        self.link.journal.findings.scan_poses.extend(reply.poses)
        ud["scan_poses"] = reply.poses
        return SUCCEEDED


class GroundGrasp(CallState[g.GraspRequest, g.GraspReply]):
    """ground(near, base_region(grasp(Obj))) from the KB's location of the object: optimal pose and region."""

    service, method, reply_type = "grounding-grasp", "ground", g.GraspReply

    def __init__(self, link: Link, obj: str, config: StartRequest) -> None:
        super().__init__(link, input_keys=("robot", "people", "clutter", "detection", "object_yaw", FAILED_GRASPS),
                         output_keys=("grounding",))
        self.obj, self.config = obj, config
        self.stage = 0

    def request(self, ud: UserDataView) -> g.GraspRequest:
        """Stage 0: among the clutter seen (with the object's own yaw, so that a side grasp comes in square to it),
        the people about, the grasps that failed closing their types round their bearings; 1: the same without the
        top grasp's sweep; 2: as the thesis does."""
        c = self.config
        robot, seen, clutter = ud["robot"], ud.get("detection"), ud.get("clutter", [])
        e_nav, e_obj = error_budget(c, seen, per_type=self.stage < 2 and bool(clutter))
        if self.stage == 2:
            return g.GraspRequest(robot, object_id=self.obj, e_nav=e_nav, e_obj=e_obj, profile=c.profile)
        arrive_s = STARTUP_S + (math.hypot(seen.x - robot.x, seen.y - robot.y) / BASE_SPEED if seen is not None else 0.0)
        return g.GraspRequest(robot, object_id=self.obj, e_nav=e_nav, e_obj=e_obj, profile=c.profile,
                              clutter=clutter, object_yaw=ud.get("object_yaw") if clutter else None,
                              failed=ud.get(FAILED_GRASPS, []), sweep=self.stage == 0, people=ud.get("people", []), arrive_s=arrive_s)

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Ground among the clutter and the people seen, round the failed grasps; when they leave no grounding, once
        more without the conservative sweep (if there is clutter), then as the thesis does (an empty surface,
        nobody about, the HDZ-g ring from which every type reaches, not one type's ring on a side the clutter
        closes): navigation still keeps clear of people and the grasp finds its way."""
        self.stage = 0
        outcome = super().execute(ud, ctx)
        if outcome == FAILED and ud.get("clutter"):
            self.stage = 1
            outcome = super().execute(ud, ctx)
        if outcome == FAILED and (ud.get("clutter") or ud.get("people") or ud.get(FAILED_GRASPS)):
            self.stage = 2
            outcome = super().execute(ud, ctx)
        return outcome

    def detail(self, request: g.GraspRequest) -> str:
        failed = ", ".join(f"{f.grasp_type} from {f.bearing_deg:.0f}°" for f in request.failed)
        return (f"ground(near, base_region(grasp({self.obj})))" + ("" if request.sweep else " without the sweep")
                + (f" round failed {failed}" if failed else ""))

    def keep(self, ud: UserDataView, reply: g.GraspReply) -> str:
        self.link.journal.findings.groundings.append(reply)
        ud["grounding"] = reply
        return SUCCEEDED


class CheckReach(CallState[g.ReachRequest, g.ReachReply]):
    """The re-check after detection (thesis eq. 4.4; docs/design.md §2.5): does the current pose reach the detected object?"""

    service, method, reply_type = "grounding-grasp", "reach", g.ReachReply

    def __init__(self, link: Link, config: StartRequest) -> None:
        super().__init__(link, outcomes=(REACHABLE, UNREACHABLE, FAILED), input_keys=("robot", "detection", "grounding"))
        self.config = config

    def request(self, ud: UserDataView) -> g.ReachRequest:
        """Against the ring of the grasp types the grounding built the region from (the HDZ-g's with all four)."""
        c, grounded = self.config, ud["grounding"].open_types
        e_nav, e_obj = error_budget(c, ud["detection"], per_type=list(grounded) != list(g.GRASP_TYPES))
        return g.ReachRequest(ud["robot"], ud["detection"], e_nav=e_nav, e_obj=e_obj, profile=c.profile, open_types=grounded)

    def detail(self, request: g.ReachRequest) -> str:
        return f"reach from {fmt_pose(request.pose)}"

    def keep(self, ud: UserDataView, reply: g.ReachReply) -> str:
        self.link.journal.findings.reach_checks.append(reply)
        return REACHABLE if reply.grasp_here else UNREACHABLE


class Navigate(CallState[sim.NavigateRequest, sim.NavigateReply]):
    """Drive the base (a subclass says where to); preempted on the way, the base is stopped where it is."""

    service, method, reply_type = "sim", "navigate", sim.NavigateReply

    def detail(self, request: sim.NavigateRequest) -> str:
        if request.pose is not None:
            return f"move to {fmt_pose(request.pose)}"
        assert request.region is not None
        return f"move into the region ({len(request.region.polygon)} vertices)"

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Make the call, with a sim stop registered for the state's pre-emption."""
        with ctx.on_preempt(functools.partial(self.stop_base, ctx.path)):
            return super().execute(ud, ctx)

    def stop_base(self, path: str) -> None:
        """Ask the simulator to stop the base (on the pre-empting thread, before the state ends); logged as a step."""
        self.link.stop_base(path)

    def keep(self, ud: UserDataView, reply: sim.NavigateReply) -> str:
        """A drive stopped short (by someone else's stop), or held up by a person or another robot past the simulator's
        patience, fails; one that arrived goes on. The closest gap to a person is kept for the result."""
        f = self.link.journal.findings
        if reply.closest_person is not None:
            f.closest_person = reply.closest_person if f.closest_person is None else min(f.closest_person, reply.closest_person)
        if reply.outcome == "stopped":
            self.link.journal.fail(f"the base was stopped at {fmt_pose(reply.pose)} before its goal")
            return FAILED
        if reply.outcome == "blocked_by_robot":  # another robot of the fleet, not a person: no grounding round people
            self.link.journal.fail(f"{reply.blocked_by} of the fleet stood in the way at {fmt_pose(reply.pose)} for longer than the "
                                   "simulator's patience")
            return FAILED
        if reply.outcome in ("blocked", "entered"):
            return self.blocked(reply)
        return self.arrived(ud, reply)

    def blocked(self, reply: sim.NavigateReply) -> str:
        """The outcome of a drive a person kept from its goal."""
        self.link.journal.fail(f"{reply.blocked_by} stood in the way at {fmt_pose(reply.pose)} for longer than the simulator's patience")
        return FAILED

    def arrived(self, ud: UserDataView, reply: sim.NavigateReply) -> str:
        """Store what an arrival brings; return the outcome."""
        return SUCCEEDED


class NavigateToScanPose(Navigate):
    """Drive to the scan pose in hand; another robot of the fleet in the way past the simulator's patience is
    IN_THE_WAY, noted in `in_the_way` (its name, as the simulator gives it, and the scan pose), not a failure; a
    person in the way past it is BLOCKED (the search drives there again)."""

    def __init__(self, link: Link, in_the_way: list[tuple[str, Pose2D]]) -> None:
        super().__init__(link, outcomes=(SUCCEEDED, FAILED, IN_THE_WAY, BLOCKED), input_keys=("scan_pose",))
        self.in_the_way = in_the_way

    def blocked(self, reply: sim.NavigateReply) -> str:
        return BLOCKED

    def request(self, ud: UserDataView) -> sim.NavigateRequest:
        return sim.NavigateRequest(pose=ud["scan_pose"])

    def keep(self, ud: UserDataView, reply: sim.NavigateReply) -> str:
        if reply.outcome == "blocked_by_robot":
            self.in_the_way.append((reply.blocked_by, ud["scan_pose"]))
            return IN_THE_WAY
        return super().keep(ud, reply)


class NavigateToGrasp(Navigate):
    """Drive into the grounded base region (done on entry), or to the exact optimal pose; the time it takes
    is the experiments' time to reach."""

    def __init__(self, link: Link, approach: Approach, config: StartRequest) -> None:
        super().__init__(link, outcomes=(SUCCEEDED, FAILED, BLOCKED, UNREACHABLE), input_keys=("grounding",))
        self.approach = approach
        self.patience_s = min(PEOPLE_WAIT_S, config.people_patience_s)
        self.watch = config.reground_on_people

    def request(self, ud: UserDataView) -> sim.NavigateRequest:
        grounding: g.GraspReply = ud["grounding"]
        watch = self.watch and self.link.journal.findings.people_regroundings < WATCHED_REGROUNDINGS
        if self.approach == "pose":
            return sim.NavigateRequest(pose=grounding.pose, patience_s=self.patience_s, watch_people=watch)
        return sim.NavigateRequest(region=grounded_region_goal(grounding), patience_s=self.patience_s, watch_people=watch)

    def refused(self, error: RpcError) -> str:
        """No way to the goal (UNREACHABLE: the grasp may be grounded elsewhere), or another failure."""
        return UNREACHABLE if error.code == "unreachable" else FAILED

    def blocked(self, reply: sim.NavigateReply) -> str:
        """People who held the base up in the region or the way, or came into them: BLOCKED, to ground again around
        them (the time held up is counted against the patience)."""
        f = self.link.journal.findings
        if reply.outcome == "blocked":
            f.people_waited_s += reply.duration_s
        f.people_blocked_by = reply.blocked_by
        f.reach_time_s += reply.duration_s
        return BLOCKED

    def arrived(self, ud: UserDataView, reply: sim.NavigateReply) -> str:
        self.link.journal.findings.reach_time_s += reply.duration_s
        return SUCCEEDED


def hand_over_room(place: Place) -> list[tuple[float, float]]:
    """Where the base may stop to hand over at `place`: a 16-gon of HAND_OVER_RADIUS round it."""
    return [(place.x + HAND_OVER_RADIUS * math.cos(a), place.y + HAND_OVER_RADIUS * math.sin(a))
            for a in (2 * math.pi * k / 16 for k in range(16))]


class NavigateToPlace(Navigate):
    """Drive near a named place, the tray (the robot's front) facing it: into the hand-over room round it or, for a
    fleet robot, into the part of it reserved for this robot (`claimed`, userdata "room"), which, arrived, it
    narrows to the spot it stands on, so that another robot can hand over beside it."""

    def __init__(self, link: Link, claimed: bool, profile: str) -> None:
        super().__init__(link, input_keys=("place", "room") if claimed else ("place",))
        self.claimed, self.profile = claimed, profile

    def request(self, ud: UserDataView) -> sim.NavigateRequest:
        place: Place = ud["place"]
        room = ud["room"] if self.claimed else Point2.of(hand_over_room(place))
        return sim.NavigateRequest(region=sim.RegionGoal(room, face=(place.x, place.y), working_direction_deg=0.0),
                                   patience_s=HANDOVER_WAIT_S if self.link.robot else None)

    def arrived(self, ud: UserDataView, reply: sim.NavigateReply) -> str:
        if self.claimed and self.link.reservations is not None:
            why = self.link.reservations.hold_spot(reply.pose.x, reply.pose.y, self.profile)
            self.link.journal.step(self.link.journal.active, "kb.update", f"reserve only the spot at {fmt_pose(reply.pose)}", why, None)
        return SUCCEEDED


class Park(Navigate):
    """A fleet robot's last move of a task, with nothing queued for it: back to its parking place (where the task's
    reset started it, the KB's `home`), out of the user's way so the next robot can hand over. SUCCEEDED once
    parked; FAILED when it did not park (a task waits for the robot, or the drive failed: logged), which the task
    takes as its fetch's outcome, the delivery being done."""

    def __init__(self, link: Link, profile: str) -> None:
        super().__init__(link, input_keys=(PARKING,))
        self.profile = profile

    def request(self, ud: UserDataView) -> sim.NavigateRequest:
        return sim.NavigateRequest(pose=ud[PARKING])

    def detail(self, request: sim.NavigateRequest) -> str:
        assert request.pose is not None
        return f"park at {fmt_pose(request.pose)}"

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Park unless another task waits for the robot (it goes on from here), its parking place reserved first (so
        that the others, grounding meanwhile, know it is on its way there)."""
        if not self.link.idle():
            return FAILED
        if self.link.reservations is not None:
            parking: Pose2D = ud[PARKING]
            why = self.link.reservations.hold_spot(parking.x, parking.y, self.profile)
            self.link.journal.step(ctx.path, "kb.update", f"reserve only the parking place {fmt_pose(parking)}", why, None)
        return super().execute(ud, ctx)

    def keep(self, ud: UserDataView, reply: sim.NavigateReply) -> str:
        if reply.outcome != "arrived":
            log.warning("%s did not park: %s at %s (%s)", self.link.robot, reply.outcome, fmt_pose(reply.pose), reply.blocked_by)
            return FAILED
        return SUCCEEDED

    def refused(self, error: RpcError) -> str:
        log.warning("%s did not park: %s", self.link.robot, error)
        return FAILED


class ResetSim(Reset):
    """Reset the simulator for the task's scenario and keep where it started the robot: a fleet robot's parking place."""

    def __init__(self, link: Link, reset: sim.ResetRequest, what: str) -> None:
        super().__init__(link, "sim", reset, sim.ResetReply, what)
        self.output_keys = (PARKING,)

    def keep(self, ud: UserDataView, reply: msgspec.Struct) -> str:
        assert isinstance(reply, sim.ResetReply)
        ud[PARKING] = reply.robot
        return SUCCEEDED


def grounded_region_goal(grounding: g.GraspReply) -> sim.RegionGoal:
    """The navigation goal for a grounded region: the outer ring of its part holding p*, facing the object with
    the working direction the grounding used (the heading of p* minus its bearing to the object)."""
    pose = grounding.pose
    region = MultiPolygon([Polygon(rings[0], rings[1:]) for rings in grounding.region.coordinates()])
    bearing = math.degrees(math.atan2(grounding.centre[1] - pose.y, grounding.centre[0] - pose.x))
    return region_goal(region, pose, grounding.centre, (pose.yaw - bearing + 180.0) % 360.0 - 180.0)


class Detect(CallState[sim.DetectRequest, sim.DetectReply]):
    """Scan from here for the object: found or not seen. Its sightings since it last may have moved (`fresh`: a
    scan pose's, or the first after a failed grasp) are kept, and the detection is their mean; with the object's
    footprint yaw and the clutter seen around it, from here and before (each piece at its latest sighting)."""

    service, method, reply_type = "sim", "detect", sim.DetectReply

    def __init__(self, link: Link, obj: str, fresh: bool = True) -> None:
        super().__init__(link, outcomes=(FOUND, NOT_SEEN, FAILED), input_keys=("clutter",) if fresh else ("clutter", SIGHTINGS),
                         output_keys=("detection", "clutter", "object_yaw", SIGHTINGS))
        self.obj, self.fresh = obj, fresh

    def request(self, ud: UserDataView) -> sim.DetectRequest:
        return sim.DetectRequest(self.obj)

    def detail(self, request: sim.DetectRequest) -> str:
        return f"detect {request.object}"

    def keep(self, ud: UserDataView, reply: sim.DetectReply) -> str:
        seen = next(d for d in reply.detections if d.name == self.obj)
        sightings = [*([] if self.fresh else ud.get(SIGHTINGS, [])), Point3D(seen.x, seen.y, seen.z)]
        ud[SIGHTINGS] = sightings
        ud["detection"] = self.link.journal.findings.detected = mean_point(sightings)
        ud["object_yaw"] = seen.yaw if seen.l > 0 and seen.w > 0 else None
        known = {b.name: b for b in ud.get("clutter", [])}  # one view sees part of the clutter: the rest has not gone
        ud["clutter"] = list({**known, **{b.name: b for b in clutter_around(seen, reply.detections)}}.values())
        return FOUND

    def refused(self, error: RpcError) -> str:
        return NOT_SEEN if error.code == "not_found" else FAILED


def clutter_around(target: sim.Detection, seen: Iterable[sim.Detection]) -> list[Box]:
    """The other objects seen on the target's surface near it, as the grounding takes clutter: footprint, yaw and
    top height."""
    return [Box(d.name, d.x, d.y, d.yaw, d.l, d.w, d.z + d.h / 2) for d in seen
            if d.name != target.name and d.l > 0 and d.w > 0 and abs(d.z - target.z) <= SAME_SURFACE
            and math.hypot(d.x - target.x, d.y - target.y) <= CLUTTER_REACH]


class SensePeople(CallState[sim.SenseHumanRequest, sim.HumanReply]):
    """Ask the human sensing who is about, with their velocities, for the grounding (nobody is no error)."""

    service, method, reply_type = "sim", "sense_human", sim.HumanReply

    def __init__(self, link: Link) -> None:
        super().__init__(link, output_keys=("people",))

    def request(self, ud: UserDataView) -> sim.SenseHumanRequest:
        return sim.SenseHumanRequest()

    def detail(self, request: sim.SenseHumanRequest) -> str:
        return "sense the people about"

    def keep(self, ud: UserDataView, reply: sim.HumanReply) -> str:
        ud["people"] = [g.Person(p.x, p.y, p.vx, p.vy, p.r, p.name) for p in reply.people]
        return SUCCEEDED

    def refused(self, error: RpcError) -> str:
        if error.code == "not_found":
            return SUCCEEDED
        return FAILED


class Grasp(CallState[sim.GraspRequest, sim.GraspReply]):
    """Grasp the object from where the base is; the simulator picks a grasp type that works."""

    service, method, reply_type = "sim", "grasp", sim.GraspReply

    def __init__(self, link: Link, obj: str) -> None:
        super().__init__(link, input_keys=("robot", GRASP_ATTEMPTS), output_keys=(GRASP_ATTEMPTS,))
        self.obj = obj

    def request(self, ud: UserDataView) -> sim.GraspRequest:
        return sim.GraspRequest(self.obj)

    def detail(self, request: sim.GraspRequest) -> str:
        return f"grasp {request.object}"

    def execute(self, ud: UserDataView, ctx: Context) -> str:
        """Count the attempt, then grasp."""
        ud[GRASP_ATTEMPTS] += 1
        return super().execute(ud, ctx)

    def keep(self, ud: UserDataView, reply: sim.GraspReply) -> str:
        self.link.journal.findings.grasp_type = reply.grasp_type
        self.link.journal.findings.grasped_from = ud["robot"]
        return SUCCEEDED


class PutOnTray(CallState[sim.PutOnTrayRequest, sim.PutOnTrayReply]):
    """Put the held object on the tray."""

    service, method, reply_type = "sim", "put_on_tray", sim.PutOnTrayReply

    def request(self, ud: UserDataView) -> sim.PutOnTrayRequest:
        return sim.PutOnTrayRequest()

    def detail(self, request: sim.PutOnTrayRequest) -> str:
        return "put on the tray"


class Deliver(CallState[sim.DeliverRequest, sim.DeliverReply]):
    """Hand the tray's objects to the user at a place."""

    service, method, reply_type = "sim", "deliver", sim.DeliverReply

    def __init__(self, link: Link, place: str) -> None:
        super().__init__(link)
        self.place = place

    def request(self, ud: UserDataView) -> sim.DeliverRequest:
        return sim.DeliverRequest(self.place)

    def detail(self, request: sim.DeliverRequest) -> str:
        return f"deliver at {request.place}"


class FindPlace(CallState[kb.PlacesRequest, kb.PlacesReply]):
    """Ask the KB where a named place is."""

    service, method, reply_type = "kb", "places", kb.PlacesReply

    def __init__(self, link: Link, place: str) -> None:
        super().__init__(link, output_keys=("place",))
        self.place = place

    def request(self, ud: UserDataView) -> kb.PlacesRequest:
        return kb.PlacesRequest()

    def detail(self, request: kb.PlacesRequest) -> str:
        return f"where is {self.place}"

    def keep(self, ud: UserDataView, reply: kb.PlacesReply) -> str:
        place = next((p for p in reply.places if p.name == self.place), None)
        if place is None:
            self.link.journal.fail(f"the KB knows no place {self.place!r}")
            return FAILED
        ud["place"] = place
        return SUCCEEDED


class TellKb(CallState[kb.UpdateRequest, kb.UpdateReply]):
    """Feed one result back to the KB (detected, not found, grasped, on tray, delivered, moved)."""

    service, method, reply_type = "kb", "update", kb.UpdateReply

    def __init__(self, link: Link, change: Callable[[UserDataView], kb.Change], input_keys: Iterable[str] = ()) -> None:
        super().__init__(link, input_keys=input_keys)
        self.change = change

    def request(self, ud: UserDataView) -> kb.UpdateRequest:
        return kb.UpdateRequest(self.change(ud), self.link.robot)

    def detail(self, request: kb.UpdateRequest) -> str:
        return f"tell the KB {fmt_change(request.change)}"


def fmt_change(change: kb.Change) -> str:
    """A KB change as the user reads it, e.g. detected(MilkBox0, Dishwasher0, -2.95, 0.20, 0.95)."""
    values = (f"{v:.2f}" if isinstance(v, float) else str(v) for v in msgspec.structs.astuple(change))
    return f"{change.__struct_config__.tag}({', '.join(values)})"
