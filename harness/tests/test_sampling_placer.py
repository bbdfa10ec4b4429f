"""The sampling placer's batched score on stored hard trials (seed 0, trials 2 to 4: one per home, scores 0 to 4):
the same score for every sample as checking the poses one at a time (its vectorised base test and its wrist reach
bound skip only checks that fail), hence the same pose picked."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness.fetch_trials import grasp_score, motion_check, scan, sim_profile
from harness.hard_world import load_trials
from services.grounding.baselines import sampled_pose
from services.grounding.errors import NoCollisionFreePose
from services.sim.grasping import GraspSolver
from services.sim.simulation import Simulation
from shared.geometry import Point3D, Pose2D
from shared.messages import sim as m
from shared.messages.grounding import GRASP_TYPES

CASES = load_trials(Path(__file__).with_name("hard_seed0_sampler.json"))
SAMPLES = 1000


def one_at_a_time(sim: Simulation, obj: Point3D):
    """The score as it was before batching: pose by pose, the base test then every grasp type's check."""
    assert sim.world is not None and sim.nav is not None
    world, nav = sim.world, sim.nav
    solver, body = GraspSolver(world.robot, world.names), world.objects["MilkBox0"]

    def score(pose: Pose2D) -> int:
        if nav.blocker(pose.x, pose.y) is not None:
            return 0
        world.robot.set_base(pose)
        return sum(solver.check(t, (obj.x, obj.y, obj.z), body).ok for t in GRASP_TYPES)

    return lambda poses: [score(q) for q in poses]


@pytest.fixture(scope="module")
def sim() -> Simulation:
    s = Simulation()
    yield s
    s.close()


@pytest.mark.parametrize("trial", CASES, ids=lambda t: f"{t.env}-{t.index}")
def test_batched_scores_and_pick_are_those_of_one_pose_at_a_time(sim: Simulation, trial) -> None:
    sim.reset(m.ResetRequest(inline=trial.scenario()))
    found = scan(sim, trial)
    assert found is not None
    seen, robot = found[0], sim.localise().pose

    def placed(scorer) -> tuple[Pose2D | str, list[int]]:
        scores: list[int] = []

        def batch(poses):
            scores.extend(scorer(poses))
            return np.array(scores)

        try:
            pick: Pose2D | str = sampled_pose(seen, robot, batch, np.random.default_rng(trial.seed), SAMPLES, sim_profile(), motion_check(sim, seen))
        except NoCollisionFreePose as exc:
            pick = str(exc)
        return pick, scores

    old_pick, old_scores = placed(one_at_a_time(sim, seen))
    new_pick, new_scores = placed(grasp_score(sim, seen))
    assert len(old_scores) == SAMPLES and len(set(old_scores)) >= 2, "a case where the score tells poses apart"
    assert new_scores == old_scores
    assert new_pick == old_pick
