"""One thesis experiment against a live system: the fetch driven into the grounded region, the same fetch driven
to the exact pose (for the time to reach), and the same scene grounded with the COB3 profile in-process."""

from __future__ import annotations

from dataclasses import dataclass

import msgspec
import zenoh
from rich.console import Console

from harness.experiments.thesis import ThesisExperiment
from harness.experiments.trace import CallTrace, Trace
from services.coordinator.fetch_display import summary
from services.coordinator.remote_fetch import run_task
from services.grounding.answers import answer_grasp
from services.grounding.scene import scenario_scene
from shared.messages.coordinator import (
    Approach,
    FetchResult,
    StartRequest,
)
from shared.messages.grounding import GraspReply

LIVE_PROFILE = "sim"
"""The simulated robot grounds with its own profile, built by `srs frs build`."""
THESIS_PROFILE = "cob3"


@dataclass(frozen=True)
class Run:
    """One fetch of the experiment: its result and what the records showed the robot do."""

    approach: Approach
    result: FetchResult
    trace: Trace

    @property
    def on_tray(self) -> bool:
        """Whether the simulator put the object on the tray and the task then succeeded."""
        return self.result.outcome == "succeeded" and self.result.obj in self.trace.tray


@dataclass(frozen=True)
class ExperimentRun:
    """An experiment done: the region run, the pose run and the COB3 grounding of the region run's scene."""

    experiment: ThesisExperiment
    region: Run
    pose: Run
    cob3: GraspReply | None

    @property
    def on_tray(self) -> bool:
        """Whether both runs put the object on the tray."""
        return self.region.on_tray and self.pose.on_tray


def run_approach(session: zenoh.Session, trace: CallTrace, exp: ThesisExperiment, approach: Approach, console: Console) -> Run:
    """Fetch the experiment's object from its reset scenario, approaching the grasp region or the exact pose."""
    console.rule(f"experiment {exp.number}: get {exp.obj} ({exp.scenario}), approach {approach}")
    result = run_task(session, StartRequest(exp.obj, scenario=exp.scenario, approach=approach, profile=LIVE_PROFILE), console, "demo")
    console.print(summary(result))
    if result.outcome == "preempted":  # the user pressed Ctrl-C and the task was cancelled: stop the demo too
        raise KeyboardInterrupt
    return Run(approach, result, trace.take(result.steps))


def cob3_grounding(exp: ThesisExperiment, run: Run) -> GraspReply | None:
    """The region run's first grounding redone with the COB3 profile: same object location, same robot pose."""
    if not run.result.groundings or run.result.found_from is None:
        return None
    scene = scenario_scene(exp.scenario, exp.obj)
    return answer_grasp(msgspec.structs.replace(scene, object=run.result.groundings[0].object, robot=run.result.found_from,
                                                profile=THESIS_PROFILE))


def run_experiment(session: zenoh.Session, exp: ThesisExperiment, console: Console) -> ExperimentRun:
    """Both runs of one experiment, then its COB3 grounding."""
    trace = CallTrace(session)
    try:
        region = run_approach(session, trace, exp, "region", console)
        pose = run_approach(session, trace, exp, "pose", console)
    finally:
        trace.close()
    return ExperimentRun(exp, region, pose, cob3_grounding(exp, region))
