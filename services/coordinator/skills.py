"""The skill layer: the fetch task's reusable skills as nested state machines over generic states — search a
workspace, approach an object to grasp it (with the reach re-check of thesis eq. 4.4), grasp (re-grounding and
retrying on failure), put on the tray, move to the user, deliver — each feeding its results back to the KB."""

from __future__ import annotations

import math

import shapely

from services.coordinator.calls import Link, Preempted
from services.coordinator.generic_states import (
    CheckReach,
    Deliver,
    Detect,
    FindPlace,
    Grasp,
    GroundGrasp,
    GroundScan,
    Localise,
    NavigateToGrasp,
    NavigateToPlace,
    NavigateToScanPose,
    PutOnTray,
    SensePeople,
    TellKb,
    fmt_pose,
    hand_over_room,
)
from services.coordinator.outcomes import (
    AGAIN,
    BLOCKED,
    EXHAUSTED,
    FAILED,
    FAILED_GRASPS,
    FOUND,
    GIVE_UP,
    GRASP_ATTEMPTS,
    IN_THE_WAY,
    NOT_FOUND,
    NOT_SEEN,
    REACHABLE,
    REGROUNDINGS,
    SIGHTINGS,
    SUCCEEDED,
    TRY_HERE,
    UNREACHABLE,
)
from services.coordinator.statemachine import (
    PREEMPTED,
    Context,
    FunctionState,
    Iterator,
    StateMachine,
    UserDataView,
)
from shared.geometry import Point2, Point3D, Pose2D
from shared.messages import grounding as g
from shared.messages import kb, sim
from shared.messages.coordinator import StartRequest
from shared.rpc import RpcError


def tell_detected(link: Link, obj: str, workspace: str) -> TellKb:
    """Tell the KB where the object was just seen."""

    def change(ud: UserDataView) -> kb.Detected:
        """The detection in userdata as a KB change."""
        seen = ud["detection"]
        return kb.Detected(obj, workspace, seen.x, seen.y, seen.z)

    return TellKb(link, change, input_keys=("detection",))


def failed_from(grasp_type: str, base: Pose2D, obj: Point3D) -> g.FailedGrasp:
    """A grasp of `grasp_type` that failed (or could not be driven to) from `base`, by its bearing from the object."""
    return g.FailedGrasp(grasp_type, math.degrees(math.atan2(base.y - obj.y, base.x - obj.x)))  # type: ignore[arg-type]


SCAN_WAIT_S = 10.0
"""How long a fleet robot another kept from some scan poses waits before it scans the workspace again."""
SCAN_WAITS = 2
"""How often it waits and scans again before its task fails naming the robot in the way."""


def search(link: Link, obj: str, workspace: str, config: StartRequest) -> StateMachine:
    """move(base, near, workspace_of(Obj)) and search(Obj): ground the scan poses, then move and look pose by
    pose until the object is seen; tell the KB where it is (SUCCEEDED) or that it is not there (NOT_FOUND). A
    person keeping the base from a scan pose makes it drive there again (`scan_retries` times), then look from where
    it stopped. A scan pose another robot of the fleet keeps the base from is passed over; when the object is not seen from the
    others, the workspace was not searched: wait for that robot and scan again (SCAN_WAITS times), then fail
    naming it and where it stands, the KB told nothing."""
    seen = ("detection", "clutter", "object_yaw", SIGHTINGS)
    in_the_way: list[tuple[str, Pose2D]] = []
    waits = [0]

    def unseen(ud: UserDataView, ctx: Context) -> str:
        """Not seen from any pose reached: not there (NOT_FOUND) if every pose was reached; else scan again after
        a wait (AGAIN), or fail naming the robot in the way (FAILED)."""
        if not in_the_way:
            return NOT_FOUND
        if waits[0] < SCAN_WAITS:
            waits[0] += 1
            in_the_way.clear()
            return PREEMPTED if ctx.wait(SCAN_WAIT_S) else AGAIN
        robot, pose = in_the_way[-1]
        try:
            bodies = link.call(ctx, "sim", "state", sim.StateRequest(), sim.SimState, f"where {robot} stands").robots
        except Preempted:
            return PREEMPTED
        except RpcError:
            bodies = []
        stands = next((b.pose for b in bodies if f"robot {b.name}" == robot), None)  # the simulator names it so
        at = "" if stands is None else f", standing at ({stands.x:.2f}, {stands.y:.2f}),"
        link.journal.fail(f"{robot} of the fleet{at} kept the base from {len(in_the_way)} of the {len(ud['scan_poses'])} scan poses "
                          f"of {workspace} (last {fmt_pose(pose)}) after {waits[0]} waits of {SCAN_WAIT_S:g} s; {obj} not seen "
                          "from the others, so not reported missing")
        return FAILED

    def drive_again(ud: UserDataView, ctx: Context) -> str:
        """A person kept the base from the scan pose past the simulator's patience: drive there again (AGAIN), up to
        `scan_retries` times a pose, then look from where the base stopped (GIVE_UP), as `srs bench fetch` does."""
        if retried[0] != ud["scan_pose"]:
            retried[:] = [ud["scan_pose"], 0]
        if retried[1] >= config.scan_retries:
            return GIVE_UP
        retried[1] += 1
        return AGAIN

    retried: list = [None, 0]  # the scan pose driven to again, and how often
    look = StateMachine(outcomes=(FOUND, NOT_SEEN, FAILED), input_keys=("scan_pose",), output_keys=seen)
    look.add("MOVE", NavigateToScanPose(link, in_the_way),
             {SUCCEEDED: "AT_WORKSPACE", FAILED: NOT_SEEN, IN_THE_WAY: NOT_SEEN, BLOCKED: "DRIVE_AGAIN"})
    look.add("DRIVE_AGAIN", FunctionState(drive_again, (AGAIN, GIVE_UP), input_keys=("scan_pose",)),
             {AGAIN: "MOVE", GIVE_UP: "DETECT"})
    look.add("AT_WORKSPACE", TellKb(link, lambda ud: kb.Moved(workspace)), {SUCCEEDED: "DETECT"})
    look.add("DETECT", Detect(link, obj))
    scan = Iterator(outcomes=(FOUND, EXHAUSTED, FAILED), items_key="scan_poses", item_key="scan_pose", body=look,
                    continue_outcomes=(NOT_SEEN,), output_keys=(*seen, "scan_pose"), body_label="POSE")

    def found_from(ud: UserDataView, ctx: Context) -> str:
        """Note the scan pose the object was seen from."""
        link.journal.findings.found_from = ud["scan_pose"]
        return SUCCEEDED

    sm = StateMachine(outcomes=(SUCCEEDED, NOT_FOUND, FAILED), output_keys=seen)
    sm.add("LOCALISE", Localise(link), {SUCCEEDED: "GROUND_SCAN_POSES"})
    sm.add("GROUND_SCAN_POSES", GroundScan(link, obj, workspace, config.profile), {SUCCEEDED: "SCAN"})
    sm.add("SCAN", scan, {FOUND: "FOUND", EXHAUSTED: "UNSEEN"})
    sm.add("UNSEEN", FunctionState(unseen, (NOT_FOUND, AGAIN, FAILED), input_keys=("scan_poses",)),
           {NOT_FOUND: "TELL_NOT_FOUND", AGAIN: "LOCALISE"})
    sm.add("FOUND", FunctionState(found_from, (SUCCEEDED,), input_keys=("scan_pose",)), {SUCCEEDED: "TELL_DETECTED"})
    sm.add("TELL_DETECTED", tell_detected(link, obj, workspace))
    sm.add("TELL_NOT_FOUND", TellKb(link, lambda ud: kb.NotFound(obj, workspace)), {SUCCEEDED: NOT_FOUND})
    return sm


def approach(link: Link, obj: str, workspace: str, config: StartRequest) -> StateMachine:
    """move(base, near, Obj) as in Fig. 4.9: ground the grasp region from the KB's location among the clutter seen
    and the people about, move into it (or to the exact pose p*, asked for or when the region cannot be entered;
    when neither can be reached and the region was one grasp type's, ground for it elsewhere or for another), detect the object
    again and tell the KB the mean of its sightings (not seen from here: the earlier ones), then check the reach
    from here against the ring of the types grounded; below the threshold, ground again from the new detection, up
    to `max_regroundings` times, then grasp from where the base stands. People who come into the region or the way while the base drives there (with
    `reground_on_people`, a few times a task), or keep it out past the drive's wait, make it ground again around them, until they have done so for
    `people_patience_s` in all: then the fetch fails naming who stood there."""

    def around_people(ud: UserDataView, ctx: Context) -> str:
        """Ground again around the people (AGAIN) unless they have held the base up past the patience (GIVE_UP)."""
        f = link.journal.findings
        if f.people_waited_s >= config.people_patience_s:
            link.journal.fail(f"{f.people_blocked_by} stood in the grasp region of {obj} or the way there for longer than the "
                              f"patience of {config.people_patience_s:g} s ({f.people_regroundings} re-groundings around people)")
            return GIVE_UP
        f.people_regroundings += 1
        return AGAIN

    def reground(ud: UserDataView, ctx: Context) -> str:
        """Ground again (AGAIN) unless the re-grounding limit is reached: then grasp from where the base stands
        (TRY_HERE), as `srs bench fetch` does. The ring is a conservative model of the arm's reach and the grasp checks
        its whole motion before it moves, so trying costs a plan and often works; a failed grasp is then grounded again
        and retried as any other, up to `max_grasp_attempts`, and ends the fetch with its own reason."""
        if ud[REGROUNDINGS] >= config.max_regroundings:
            return TRY_HERE
        ud[REGROUNDINGS] += 1
        return AGAIN

    def other_type(ud: UserDataView, ctx: Context) -> str:
        """The base cannot get where the one grasp type grounded works: ground again with it closed round that
        bearing (AGAIN), unless the region was built from several types (GIVE_UP, with the drive's reason)."""
        grounding: g.GraspReply = ud["grounding"]
        if len(grounding.open_types) != 1:
            return GIVE_UP
        ud[FAILED_GRASPS] = [*ud.get(FAILED_GRASPS, []), failed_from(grounding.open_types[0], grounding.pose, ud["detection"])]
        ud[REGROUNDINGS] += 1
        return AGAIN

    move = "MOVE" if config.approach == "region" else "MOVE_TO_POSE"
    keys = ("detection", "clutter", "object_yaw", SIGHTINGS, FAILED_GRASPS, REGROUNDINGS)
    sm = StateMachine(outcomes=(SUCCEEDED, FAILED), input_keys=keys, output_keys=("robot", "grounding", *keys))
    sm.add("LOCALISE", Localise(link), {SUCCEEDED: "SENSE_PEOPLE"})
    sm.add("SENSE_PEOPLE", SensePeople(link), {SUCCEEDED: "GROUND_REGION"})
    sm.add("GROUND_REGION", GroundGrasp(link, obj, config), {SUCCEEDED: move})
    if config.approach == "region":
        sm.add("MOVE", NavigateToGrasp(link, "region", config),
               {SUCCEEDED: "DETECT", FAILED: "MOVE_TO_POSE", UNREACHABLE: "MOVE_TO_POSE", BLOCKED: "PEOPLE"})
    sm.add("MOVE_TO_POSE", NavigateToGrasp(link, "pose", config),
           {SUCCEEDED: "DETECT", BLOCKED: "PEOPLE", UNREACHABLE: "OTHER_TYPE"})
    sm.add("OTHER_TYPE", FunctionState(other_type, (AGAIN, GIVE_UP), input_keys=("grounding", "detection", FAILED_GRASPS, REGROUNDINGS),
                                       output_keys=(FAILED_GRASPS, REGROUNDINGS)), {AGAIN: "GROUND_REGION", GIVE_UP: FAILED})
    sm.add("PEOPLE", FunctionState(around_people, (AGAIN, GIVE_UP)), {AGAIN: "LOCALISE", GIVE_UP: FAILED})
    sm.add("DETECT", Detect(link, obj, fresh=False), {FOUND: "TELL_DETECTED", NOT_SEEN: "LOCALISE_HERE"})
    sm.add("TELL_DETECTED", tell_detected(link, obj, workspace), {SUCCEEDED: "LOCALISE_HERE"})
    sm.add("LOCALISE_HERE", Localise(link), {SUCCEEDED: "CHECK_REACH"})
    sm.add("CHECK_REACH", CheckReach(link, config), {REACHABLE: SUCCEEDED, UNREACHABLE: "REGROUND"})
    sm.add("REGROUND", FunctionState(reground, (AGAIN, TRY_HERE), input_keys=(REGROUNDINGS,), output_keys=(REGROUNDINGS,)),
           {AGAIN: "GROUND_REGION", TRY_HERE: SUCCEEDED})
    return sm


def grasp(link: Link, obj: str, workspace: str, config: StartRequest) -> StateMachine:
    """grasp(Obj) from where the approach left the base; on failure detect the object again from here (the grasp
    may have moved it) and tell the KB, close the type that failed round the bearing it failed from when the region
    was built from that one type, ground again, re-approach and retry, up to `max_grasp_attempts` grasps in all, then fail with the last reason."""

    def retry(ud: UserDataView, ctx: Context) -> str:
        """Try again (AGAIN), the type grounded closed where it failed from, unless the attempts are used up (GIVE_UP,
        with the reason)."""
        if ud[GRASP_ATTEMPTS] >= config.max_grasp_attempts:
            link.journal.fail(f"no grasp of {obj} after {ud[GRASP_ATTEMPTS]} attempts; last: {link.journal.findings.reason}")
            return GIVE_UP
        if len(grounded := ud["grounding"].open_types) == 1:
            ud[FAILED_GRASPS] = [*ud.get(FAILED_GRASPS, []), failed_from(grounded[0], ud["robot"], ud["detection"])]
        return AGAIN

    counters = (GRASP_ATTEMPTS, REGROUNDINGS)  # the re-approach grounds again too
    seen = ("detection", "clutter", "object_yaw", SIGHTINGS)
    sm = StateMachine(outcomes=(SUCCEEDED, FAILED), input_keys=("robot", "grounding", FAILED_GRASPS, *seen, *counters),
                      output_keys=(FAILED_GRASPS, *counters))
    sm.add("GRASP", Grasp(link, obj), {SUCCEEDED: "TELL_GRASPED", FAILED: "RETRY"})
    sm.add("RETRY", FunctionState(retry, (AGAIN, GIVE_UP), input_keys=(GRASP_ATTEMPTS, "grounding", "robot", "detection", FAILED_GRASPS),
                                  output_keys=(FAILED_GRASPS,)), {AGAIN: "DETECT_AGAIN", GIVE_UP: FAILED})
    sm.add("DETECT_AGAIN", Detect(link, obj), {FOUND: "TELL_DETECTED", NOT_SEEN: "REAPPROACH"})
    sm.add("TELL_DETECTED", tell_detected(link, obj, workspace), {SUCCEEDED: "REAPPROACH"})
    sm.add("REAPPROACH", approach(link, obj, workspace, config), {SUCCEEDED: "GRASP"})
    sm.add("TELL_GRASPED", TellKb(link, lambda ud: kb.Grasped(obj)))
    return sm


def put_on_tray(link: Link, obj: str) -> StateMachine:
    """put_on_tray(Obj), and tell the KB."""
    sm = StateMachine(outcomes=(SUCCEEDED, FAILED))
    sm.add("PUT_ON_TRAY", PutOnTray(link), {SUCCEEDED: "TELL_ON_TRAY"})
    sm.add("TELL_ON_TRAY", TellKb(link, lambda ud: kb.OnTray(obj)))
    return sm


HAND_OVER_WAIT_S = 1.0
"""How long a fleet robot the others leave no hand-over room waits before it looks again."""
HAND_OVER_PATIENCE_S = 180.0
"""How long it waits in all before its task fails."""


def move_to_user(link: Link, place: str, profile: str) -> StateMachine:
    """move(base, near, User): find the user's place in the KB, drive near it, tell the KB. A fleet robot first
    reserves the part of the hand-over room round the user the others' regions leave it (waiting while they leave
    none), so two robots delivering at once do not plan to stand in overlapping regions."""
    reservations = link.reservations

    def claim(ud: UserDataView, ctx: Context) -> str:
        """Reserve a part of the room round the user (SUCCEEDED, userdata "room"), waiting while there is none."""
        assert reservations is not None
        room = shapely.Polygon(hand_over_room(ud["place"]))
        waited = 0.0
        while True:
            try:
                part = reservations.hand_over(room, profile)
            except RpcError as exc:
                link.journal.fail(f"the KB could not share out the room round {place} to hand over in: {exc.message}")
                return FAILED
            if part is not None:
                ud["room"] = Point2.of(part.exterior.coords[:-1])
                link.journal.step(ctx.path, "kb.update", f"reserve room round {place} to hand over in ({part.area:.2f} m², "
                                  f"after {waited:.0f} s)", "", None)
                return SUCCEEDED
            if waited >= HAND_OVER_PATIENCE_S:
                link.journal.fail(f"the other robots' regions left no room round {place} to hand over in for {waited:.0f} s")
                return FAILED
            if ctx.wait(HAND_OVER_WAIT_S):
                return PREEMPTED
            waited += HAND_OVER_WAIT_S

    sm = StateMachine(outcomes=(SUCCEEDED, FAILED))
    sm.add("FIND_PLACE", FindPlace(link, place), {SUCCEEDED: "MOVE" if reservations is None else "CLAIM_ROOM"})
    if reservations is not None:
        sm.add("CLAIM_ROOM", FunctionState(claim, (SUCCEEDED, FAILED), input_keys=("place",), output_keys=("room",)), {SUCCEEDED: "MOVE"})
    sm.add("MOVE", NavigateToPlace(link, reservations is not None, profile), {SUCCEEDED: "TELL_MOVED"})
    sm.add("TELL_MOVED", TellKb(link, lambda ud: kb.Moved(place)))
    return sm


def deliver(link: Link, obj: str, place: str) -> StateMachine:
    """deliver(Obj) to the user at `place`, and tell the KB; a fleet robot then lets its spot by the user go, before
    it parks or takes up its next task, for the next robot to hand over in."""
    reservations = link.reservations

    def release(ud: UserDataView, ctx: Context) -> str:
        """Reserve nothing any more (a KB that does not answer is logged: the next grounding replaces it anyway)."""
        assert reservations is not None
        link.journal.step(ctx.path, "kb.update", "reserve nothing: handed over", reservations.release(), None)
        return SUCCEEDED

    sm = StateMachine(outcomes=(SUCCEEDED, FAILED))
    sm.add("DELIVER", Deliver(link, place), {SUCCEEDED: "TELL_DELIVERED"})
    sm.add("TELL_DELIVERED", TellKb(link, lambda ud: kb.Delivered(obj)), None if reservations is None else {SUCCEEDED: "RELEASE"})
    if reservations is not None:
        sm.add("RELEASE", FunctionState(release, (SUCCEEDED,)))
    return sm
