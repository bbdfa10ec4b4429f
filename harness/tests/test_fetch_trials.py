"""The fetch trials of `srs bench fetch` on the real simulator and grounding core: a quick variant (12 trials,
a sampler of 200 samples) run by every method, plus hand-placed objects where the outcome is known."""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

from harness.cli import bench_fetch
from harness.fetch_trials import (
    ENVIRONMENTS,
    METHODS,
    MILK,
    Outcome,
    Trial,
    ground,
    make_trials,
    run_trial,
    run_trials,
    summarise,
)
from services.sim.simulation import Simulation
from shared.environment import GraspableObject
from shared.geometry import Point3D
from shared.messages import sim as m

TRIALS = 12
SAMPLES = 200


def hand_placed(parent: str, x: float, y: float, env: str = "ipa-kitchen") -> Trial:
    """A trial with the milk box put at (x, y) on `parent`, the KB's estimate 10 cm off."""
    return Trial(100, env, GraspableObject("MilkBox0", "MilkBox", parent, x, y, *MILK), (x + 0.1, y), 7)


@pytest.fixture(scope="module")
def sim() -> Simulation:
    s = Simulation()
    yield s
    s.close()


@pytest.fixture(scope="module")
def quick() -> tuple[list[Trial], list[Outcome]]:
    trials = make_trials(TRIALS, seed=5)
    return trials, run_trials(trials, METHODS, SAMPLES)


def test_every_method_runs_the_same_trials(quick: tuple[list[Trial], list[Outcome]]) -> None:
    trials, outcomes = quick
    assert [t.env for t in trials] == [ENVIRONMENTS[k % 3] for k in range(TRIALS)]
    for method in METHODS:
        assert sorted(o.trial for o in outcomes if o.method == method) == list(range(TRIALS))
    for t in trials:
        detected = {o.detected for o in outcomes if o.trial == t.index}
        assert len(detected) == 1 and None not in detected, detected
        (x, y), = detected
        assert math.hypot(x - t.obj.x, y - t.obj.y) <= 0.005 + 1e-9
    assert make_trials(3, seed=5) == trials[:3]


def test_figures_are_rates_and_the_region_is_reached_sooner(quick: tuple[list[Trial], list[Outcome]]) -> None:
    _, outcomes = quick
    figures = summarise(outcomes)
    for by_env in figures["methods"].values():
        assert sum(by_env[e]["trials"] for e in ENVIRONMENTS) == by_env["all"]["trials"] == TRIALS
        assert all(0.0 <= s["success"] <= 1.0 and s["regroundings_per_task"] >= 0 for s in by_env.values())
    region = {o.trial: o.reach_s for o in outcomes if o.method == "ours" and o.reach_s is not None}
    pose = {o.trial: o.reach_s for o in outcomes if o.method == "ours-pose" and o.reach_s is not None}
    assert region.keys() & pose.keys()
    assert all(region[k] < pose[k] for k in region.keys() & pose.keys())
    assert 0.0 < figures["region_vs_pose_saving"]["all"] < 1.0
    assert figures["grounding_speedup_vs_sampling"]["p50"] > 1.0


def test_ours_grasps_experiment_1s_milk(sim: Simulation) -> None:
    trial = hand_placed("Dishwasher0", -2.95, 0.2)
    region, pose = run_trial(sim, trial, "ours", SAMPLES), run_trial(sim, trial, "ours-pose", SAMPLES)
    assert region.success and pose.success, (region.reason, pose.reason)
    assert region.regroundings == 0 and region.reach_s < pose.reach_s


def test_naive_fails_far_from_the_edge_where_ours_grasps(sim: Simulation) -> None:
    trial = hand_placed("Table0", 0.65, 1.18)
    naive, ours = run_trial(sim, trial, "naive", SAMPLES), run_trial(sim, trial, "ours", SAMPLES)
    assert not naive.success and "out of reach" in naive.reason, naive.reason
    assert ours.success, ours.reason


def test_the_sampler_pose_grasps_by_construction(sim: Simulation) -> None:
    trial = hand_placed("Dishwasher0", -2.95, 0.2)
    sim.reset(m.ResetRequest(inline=trial.scenario()))
    start = sim.world.robot.base_pose()
    truth = sim.world.object_position("MilkBox0")
    goal = ground("sampling", sim, trial, Point3D(truth.x, truth.y, truth.z), start, SAMPLES)
    assert sim.world.robot.base_pose() == start
    sim.world.robot.set_base(goal.pose)
    assert sim.grasp(m.GraspRequest("MilkBox0")).object == "MilkBox0"


def test_bench_prints_a_table_then_one_json_line() -> None:
    result = CliRunner().invoke(bench_fetch, ["--trials", "3", "--samples", "50", "--seed", "2"])
    assert result.exit_code == 0, result.output
    assert "srs bench fetch" in result.output
    last = json.loads(result.output.strip().splitlines()[-1])
    assert last["bench"] == "fetch" and sorted(last["methods"]) == sorted(METHODS) and last["trials"] == 3
