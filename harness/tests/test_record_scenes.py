"""Recording the hard world's groundings as stored scenes (harness/record_scenes.py) on the real simulator: each
grounding ours asks for is heard once, and a heard scene grounds, through the stored scenes' own path, to the goal
the fetch went to."""

from __future__ import annotations

import math
from pathlib import Path

import msgspec

from harness.fetch_trials import run_trial
from harness.hard_world import make_hard_trials
from harness.record_scenes import after_failures, append
from services.grounding.hard_scenes import HardScene, answer, ground_scene, load_hard_scenes
from services.sim.simulation import Simulation


def test_each_grounding_of_ours_is_heard_as_a_scene_that_grounds_to_its_goal() -> None:
    trial = make_hard_trials(3, seed=0, people=True)[2]
    heard: list[HardScene] = []
    sim = Simulation()
    try:
        outcome = run_trial(sim, trial, "ours", 1, heard.append)
    finally:
        sim.close()
    assert len(heard) == len(outcome.ground_s) > 0
    assert {(s.trial, s.env) for s in heard} == {(trial.index, trial.env)}
    assert outcome.goal is not None
    pose = ground_scene(heard[-1]).pose
    assert math.hypot(pose.x - outcome.goal.x, pose.y - outcome.goal.y) < 1e-9


def test_scenes_after_failures_are_appended_with_their_answers(tmp_path: Path) -> None:
    first = load_hard_scenes()[0]
    plain = HardScene(first.trial, first.env, first.robot, first.object, first.e, first.clutter, first.object_yaw)
    unswept = msgspec.structs.replace(plain, sweep=False)
    store = tmp_path / "scenes.json"
    store.write_bytes(msgspec.json.encode([first]))
    assert after_failures([plain, unswept]) == [unswept]
    assert append(store, [unswept]) == 1
    kept = msgspec.json.decode(store.read_bytes(), type=list[HardScene])
    assert kept == [first, msgspec.structs.replace(unswept, answer=answer(unswept))]
