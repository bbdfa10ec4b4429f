"""Messages of the coordinator service (srs/v1/coordinator/<method>): start a fetch task, ask its status,
pause, resume or cancel it, and the events stream srs/v1/coordinator/events. Yaw in degrees."""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from shared.environment import Scenario
from shared.geometry import Point3D, Pose2D
from shared.messages.grounding import GraspReply, ReachReply

TaskState = Literal["queued", "running", "paused", "succeeded", "failed", "preempted", "interrupted"]
"""queued: waiting for the robot's earlier tasks to end (its place in the queue is the status's `queue_position`)."""
Outcome = Literal["succeeded", "failed", "preempted", "interrupted"]
"""interrupted: the coordinator restarted under the task and could not safely go on with it (the reason says
after which step)."""
Approach = Literal["region", "pose"]
"""region: drive into the grounded base region (done on entry); pose: drive to the exact optimal pose."""


class StartRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Fetch `obj` for the user. With `reset`, sim and KB are first reset for the scenario: `inline`, else the
    shipped `scenario`, else one made from map `env` (its objects are both truth and belief, robot at home).
    Without `reset` the running system is used as it is. A higher `priority` preempts the running task; an equal
    or lower one waits in the robot's queue (higher priorities first, then in the order they came)."""

    obj: str
    env: str = ""
    scenario: str = ""
    inline: Scenario | None = None
    reset: bool = True
    priority: int = 0
    approach: Approach = "region"
    max_grasp_attempts: Annotated[int, msgspec.Meta(ge=1, le=100)] = 3
    max_regroundings: Annotated[int, msgspec.Meta(ge=0, le=100)] = 2
    """How often the reach re-check below its threshold grounds again; past it the grasp is tried where the base
    stands (as `srs bench fetch` does), its own failure then ending the fetch."""
    max_replans: Annotated[int, msgspec.Meta(ge=0, le=100)] = 5
    e_nav: Annotated[float, msgspec.Meta(ge=0, le=1)] = 0.02
    """Navigation error (m), as in GraspRequest: 0 to 1 m."""
    e_obj: Annotated[float, msgspec.Meta(ge=0, le=1)] = 0.005
    profile: str = "cob3"
    people_patience_s: Annotated[float, msgspec.Meta(gt=0, le=3600)] = 60.0
    """How long (sim seconds, summed) people may keep the base out of its grasp region, re-grounding around them
    each time, before the fetch fails saying who stood there."""
    scan_retries: Annotated[int, msgspec.Meta(ge=0, le=100)] = 2
    """How often a drive to a scan pose a person kept the base from (past the simulator's patience) is made again
    before the robot looks from where it stopped (as `srs bench fetch` does): the wait is bounded by this many
    patiences."""
    reground_on_people: bool = True
    """Ground again around a person as soon as they come into the grasp region or the way there (issue 15 §3), a few
    times a task; false: only once they have held the base up for the drive's wait."""
    crowd_patience_s: Annotated[float, msgspec.Meta(ge=0, le=3600)] | None = None
    """A fleet robot the others' regions leave only a compromise waits this long (wall seconds) for them to move on
    before taking it; None: the coordinator's configured patience."""


class StartReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The new task's id, the id of the task it preempted ("" if none), and its place in the queue (1: next to
    run; 0: it runs now)."""

    task_id: str
    preempted: str = ""
    queue_position: int = 0


class TaskRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Names one task: for status, pause, resume and cancel."""

    task_id: str


class StepRecord(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """One call the task made: which skill, which service method, what for, how it ended and its sim time
    (`duration_s` of simulated time for sim actions, 0 otherwise; `sim_time` the sim clock after it, if known)."""

    index: int
    path: str
    call: str
    detail: str
    ok: bool
    reason: str
    duration_s: float
    sim_time: float | None = None


class FetchResult(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, kw_only=True):
    """What a finished task did, for the user and the experiments: the workspaces searched and their scan poses,
    where the object was found and seen, every grasp grounding (the first, then each re-grounding), the reach
    checks, the sim time to reach the grasp region (or pose), the grasp, and the outcome with its reason."""

    obj: str
    scenario: str
    outcome: Outcome
    reason: str
    workspaces: list[str]
    scan_poses: list[Pose2D]
    found_from: Pose2D | None = None
    detected: Point3D | None = None
    groundings: list[GraspReply]
    reach_checks: list[ReachReply]
    regroundings: int
    grasped_from: Pose2D | None = None
    reach_time_s: float
    grasp_type: str
    grasp_attempts: int
    replans: int
    steps: int
    sim_time_s: float
    people_regroundings: int = 0
    """How often a person in the region or the path held the base up and the grasp was grounded again around them."""
    closest_person: float | None = None
    """The smallest gap (m, edge to edge) between the base and a person on its drives, if people walked about."""


class TaskStatus(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A task now: its state, the state-machine path running, the calls so far and, once over, its result;
    `resumes`: how often it went on after a restart (of the coordinator, or of the simulator under it)."""

    task_id: str
    obj: str
    priority: int
    state: TaskState
    active: str
    steps: list[StepRecord]
    result: FetchResult | None = None
    resumes: int = 0
    queue_position: int = 0
    """While queued, its place in the robot's queue (1: next to run); 0 otherwise."""
    interrupted: str = ""
    """What last stopped the task under it and where it had got to (the coordinator stopped or crashed, the
    simulator restarted), "" if nothing did; it then went on (`resumes` counts how often) or ended `interrupted`."""


class QueueRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """queue(): what the robot has to do before it is free."""


class QueuedTask(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """One task the robot has not finished: its id, state and request (a dispatcher estimates its time from it)."""

    task_id: str
    state: TaskState
    request: StartRequest
    interrupted: str = ""
    """As TaskStatus.interrupted: what last stopped the task under it and where it had got to, "" if nothing did."""


class QueueReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The running (or paused) task first, if any, then the queued ones in the order they will run."""

    tasks: list[QueuedTask]


class TaskEvent(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Published on `events`, in `seq` order per task: a state entered or left ("enter"/"outcome", with its
    path and outcome), a call done ("step"), or the task's state changed ("task", with the result once over)."""

    task_id: str
    seq: int
    kind: Literal["enter", "outcome", "step", "task"]
    state: TaskState
    path: str = ""
    outcome: str = ""
    step: StepRecord | None = None
    result: FetchResult | None = None
