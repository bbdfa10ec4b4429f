"""Messages of the simulator service (srs/v1/sim/<method>, docs/design.md §5). Every reply carries the simulated
time the action took (`duration_s`) and the sim clock after it (`sim_time`)."""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from shared.environment import Scenario
from shared.geometry import Point2, Point3D, Pose2D

GraspTypeName = Literal["front", "top", "left", "right"]


class ResetRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Start a scenario: a shipped one by name, or an inline Scenario (tests, randomised benchmarks)."""

    scenario: str = ""
    inline: Scenario | None = None


class ResetReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The scenario now running: its map, the robot's start pose and the objects placed."""

    scenario: str
    env: str
    robot: Pose2D
    objects: list[str]
    duration_s: float
    sim_time: float


class LocaliseRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Ask where the base is."""


class LocaliseReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The base pose estimate: the true pose plus noise up to e_nav."""

    pose: Pose2D
    duration_s: float
    sim_time: float


class RegionGoal(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A base region to enter (polygon, its vertices) and its heading rule: face `face` with the
    working direction (heading = bearing to face + working_direction_deg), else the fixed `yaw`."""

    polygon: list[Point2]
    face: tuple[float, float] | None = None
    working_direction_deg: float = 180.0
    yaw: float | None = None


class NavigateRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Drive to an exact pose or into a region: exactly one of the two."""

    pose: Pose2D | None = None
    region: RegionGoal | None = None
    patience_s: Annotated[float, msgspec.Meta(gt=0, le=600)] | None = None
    """How long the base waits for people in its way or its region before it gives up, "blocked" (default 20 s, at
    most 10 min: a drive among people ends after 3 patiences of waiting in all)."""
    watch_people: bool = False
    """End the drive, outcome "entered", as soon as a person who was not there at its start comes within the base's
    clearance of the goal (its region, or its pose) or of the way ahead: the caller may ground again around them
    (issue 15 §3) rather than wait for them."""


NavigateOutcome = Literal["arrived", "stopped", "blocked", "blocked_by_robot", "entered"]


class NavigateReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Where navigation ended (its goal, or where `stop` left the base), the path driven and how long it took."""

    pose: Pose2D
    path: list[Point2]
    length: float
    exact: bool
    duration_s: float
    sim_time: float
    outcome: NavigateOutcome = "arrived"
    blocked_by: str = ""
    """Who stood in the way for longer than the simulator's patience (outcome "blocked" for a person,
    "blocked_by_robot" for another robot of a shared world, named "robot <name>"), or which person came into the goal
    or the way of a drive watching for people (outcome "entered"; robots coming near never end a drive so)."""
    closest_person: float | None = None
    """The smallest gap (m, edge to edge) to a person on the way, if people walk about (never another robot)."""
    closest_robot: float | None = None
    """The smallest gap (m, edge to edge) to another robot's body on the way, in a shared world."""


class EstimateRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """estimate(obj, profile, start, user): how long a fetch of the object centred at `obj` (z: its altitude) would
    take this robot from `start` (default: where it is): to within the reach of `profile` at that altitude, the
    handling, and on to place `user`; a dispatcher's question, nothing moves."""

    obj: Point3D
    profile: str = "cob3"
    start: Point2 | None = None
    user: str = "order"


class EstimateReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The estimate in simulated seconds; None when the robot has no way there (or cannot reach that altitude)."""

    seconds: float | None


class StopRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Stop the navigation in progress: the base stays where it got to."""


class StopReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Whether a navigation was interrupted, and where the base is now."""

    stopped: bool
    pose: Pose2D
    duration_s: float
    sim_time: float


class DetectRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Scan from the current pose; with `object`, fail unless that object is seen."""

    object: str = ""


class Detection(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """One object seen: its name, class and measured centre (noise up to e_obj on the floor plane), and its box:
    footprint l x w (m) turned by yaw (degrees), height h."""

    name: str
    cls: str
    x: float
    y: float
    z: float
    l: float = 0.0
    w: float = 0.0
    h: float = 0.0
    yaw: float = 0.0


class DetectReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Every object inside the scan footprint and in line of sight."""

    detections: list[Detection]
    duration_s: float
    sim_time: float


class GraspRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Grasp an object from the current pose; without a type the simulator chooses one that works."""

    object: str
    grasp_type: GraspTypeName | None = None


class GraspPhase(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """One phase of a grasp motion (to pre-grasp, approach, close, lift, retreat): its sim time and what happened."""

    name: str
    duration_s: float
    detail: str


class GraspReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The grasp done: its type, the arm configuration it grasped in and its phases (their durations add up
    to `duration_s`); the arm is back in the carry pose holding the object."""

    object: str
    grasp_type: GraspTypeName
    joints: list[float]
    duration_s: float
    sim_time: float
    phases: list[GraspPhase] = []


class PutOnTrayRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Put the object in the gripper on the tray."""


class PutOnTrayReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """What is now on the tray."""

    object: str
    tray: list[str]
    duration_s: float
    sim_time: float


class DeliverRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Hand what is on the tray to the user at a place of the map."""

    place: str = "order"


class DeliverReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The objects handed over."""

    objects: list[str]
    place: str
    duration_s: float
    sim_time: float


class HumanWalkRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Make a person walk a polyline at `speed` m/s, starting `delay_s` sim seconds from now."""

    path: list[Point2]
    speed: float = 0.8
    delay_s: float = 0.0


class HumanWalkReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """When the walk starts and ends on the sim clock."""

    start_time: float
    end_time: float
    duration_s: float
    sim_time: float


class SenseHumanRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Ask where the person is now."""


class PersonSeen(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """One person the human sensing sees: name, position, velocity (m/s), radius, whether under way."""

    name: str
    x: float
    y: float
    vx: float
    vy: float
    r: float
    walking: bool


class HumanReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The person's position and radius, and whether they are still walking; `people`: everyone seen."""

    x: float
    y: float
    r: float
    walking: bool
    duration_s: float
    sim_time: float
    people: list[PersonSeen] = []


class StateRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Ask for the simulator's state."""


class RobotPose(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """One robot of a shared world and where its body is."""

    name: str
    pose: Pose2D


class SimState(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The world state stream (srs/v1/sim/world) and the `state` reply: scenario, true pose, sim clock, load."""

    scenario: str
    pose: Pose2D
    sim_time: float
    holding: str | None = None
    tray: list[str] = []
    human: tuple[float, float] | None = None
    clock_ns: int = 0
    """Where `sim_time` lies on the logs' timeline (ns): what the simulator's viewer channels are logged at."""
    boot: str = ""
    """This simulator process's identity, new at every start: a caller that sees it change knows the simulator
    restarted under it (and that the world it knew may be gone)."""
    robots: list[RobotPose] = []
    """Every robot's body in this simulator's world, this one's included, when it serves several robots in one
    world (a fleet); empty for one robot."""
    closest_robot: float | None = None
    """In a fleet's world: the smallest gap (m, edge to edge) between two robots' bodies since it was loaded, taken
    at every step of every drive."""
