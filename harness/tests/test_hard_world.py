"""The hard world of `srs bench fetch --world hard` on the real simulator: clutter and sensor errors drawn as
data, trials saved and run again exactly, failures by phase, one picture per failure category."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from harness.cli import bench_fetch, progress_line
from harness.fetch_trials import ENVIRONMENTS, METHODS, Outcome, remember, run_trial, run_trials, stats
from harness.hard_world import (
    CLUTTER_COUNT,
    CLUTTER_RADIUS,
    E_NAV_MAX,
    E_OBJ_MAX,
    WANDER,
    append_outcome,
    footprint,
    load_outcomes,
    load_trials,
    make_hard_trials,
    save_trials,
)
from services.sim.simulation import Simulation
from shared.messages import sim as m


@pytest.fixture(scope="module")
def trials() -> list:
    return make_hard_trials(3, seed=4)


def test_clutter_stands_around_the_target_on_its_surface(trials: list) -> None:
    assert [t.env for t in trials] == list(ENVIRONMENTS)
    for t in trials:
        assert CLUTTER_COUNT[0] <= len(t.clutter) <= CLUTTER_COUNT[1]
        target = footprint(t.obj)
        for c in t.clutter:
            assert c.parent == t.obj.parent and math.hypot(c.x - t.obj.x, c.y - t.obj.y) <= CLUTTER_RADIUS
            assert footprint(c).distance(target) > 0
        assert all(footprint(a).distance(footprint(b)) > 0 for i, a in enumerate(t.clutter) for b in t.clutter[i + 1:])
        assert 0 < t.e_nav <= E_NAV_MAX and 0 < t.e_obj <= E_OBJ_MAX


def test_trials_are_data_that_repeat_exactly(trials: list, tmp_path: Path) -> None:
    path = tmp_path / "trials.json"
    save_trials(trials, path)
    again = load_trials(path)
    assert again == trials
    first = run_trials(trials[:1], ["ours", "naive"], 20)
    second = run_trials(again[:1], ["ours", "naive"], 20)
    assert [(o.success, o.phase, o.reason, o.final) for o in first] == [(o.success, o.phase, o.reason, o.final) for o in second]
    for o in first:
        assert o.success == (o.phase == "")


def test_bench_hard_world_reports_failures_by_phase_and_draws_them(trials: list, tmp_path: Path) -> None:
    path = tmp_path / "trials.json"
    save_trials(trials, path)
    out = tmp_path / "pictures"
    result = CliRunner().invoke(bench_fetch, ["--world", "hard", "--trials-file", str(path), "--samples", "20", "--pictures", str(out)])
    assert result.exit_code == 0, result.output
    last = json.loads(result.output.strip().splitlines()[-1])
    assert last["world"] == "hard" and last["trials"] == 3 and last["targets"]["ours_success"] == 0.95
    for by_env in last["methods"].values():
        s = by_env["all"]
        assert sum(s["failures"].values()) == round((1 - s["success"]) * s["trials"])
    drawn = sorted(Path(p).name for p in last["pictures"])
    assert drawn == sorted({f"{m}-{phase}.png".replace(": ", "-").replace(" ", "-") for m, by_env in last["methods"].items() for phase in by_env["all"]["failures"]})
    assert all((out / name).stat().st_size > 10_000 for name in drawn)


def test_a_bad_trials_file_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("[{]")
    result = CliRunner().invoke(bench_fetch, ["--trials-file", str(bad)])
    assert result.exit_code != 0 and "cannot read trials" in result.output and "Traceback" not in result.output


def test_people_stay_away_from_the_target_and_the_robot_never_touches_them() -> None:
    walked = make_hard_trials(3, seed=5, people=True)
    assert all(t.people for t in walked)
    for t in walked:
        for w in t.people:
            for stay in (w.route[0], w.route[-1]):
                assert WANDER[0] <= math.hypot(stay.x - t.obj.x, stay.y - t.obj.y) <= WANDER[1]
    outcomes = run_trials(walked, ["ours"])
    figures = stats(outcomes)
    assert figures["human_collisions"] == 0 and figures["human_clearance_min"] is not None and figures["human_clearance_min"] > 0
    assert figures["base_moves_within_clearance"] == 0


def test_a_failure_picture_frames_whole_what_the_failure_is_about(trials: list, tmp_path: Path) -> None:
    from harness.failure_pictures import FOOTPRINT, draw_failure, view
    from harness.fetch_trials import Outcome
    from shared.geometry import Pose2D

    t = trials[0]
    reason = "grasp failed: " + "; ".join(f"{k}: no IK solution for the grasp (gripper {k} cm)" for k in range(12))
    far = Outcome(t.index, t.env, "ours", False, reason, "grasp: grasp pose", detected=(t.obj.x + 0.02, t.obj.y),
                  goal=Pose2D(t.obj.x + 1.6, t.obj.y - 1.1, 90.0), final=Pose2D(t.obj.x - 1.5, t.obj.y + 0.2, 0.0),
                  region=((t.obj.x + 1.5, t.obj.y - 1.0), (t.obj.x + 1.7, t.obj.y - 1.0), (t.obj.x + 1.6, t.obj.y - 1.2)))
    (x0, x1), (y0, y1) = view(t, far)
    for pose in (far.goal, far.final):
        assert pose is not None
        assert x0 < pose.x - FOOTPRINT and pose.x + FOOTPRINT < x1 and y0 < pose.y - FOOTPRINT and pose.y + FOOTPRINT < y1
    for c in t.clutter:
        cx0, cy0, cx1, cy1 = footprint(c).bounds
        assert x0 < cx0 and cx1 < x1 and y0 < cy0 and cy1 < y1
    near = Outcome(t.index, t.env, "ours", False, "not seen from any scan pose", "scan")
    (nx0, nx1), (ny0, ny1) = view(t, near)
    assert nx1 - nx0 >= 2.0 - 1e-9 and ny1 - ny0 >= 2.0 - 1e-9 and nx0 < t.obj.x < nx1 and ny0 < t.obj.y < ny1
    import matplotlib.pyplot as plt

    path = draw_failure(t, far, tmp_path / "far.png")
    assert path.stat().st_size > 10_000 and not plt.get_fignums()  # drawn, and the figure closed


def test_what_one_view_missed_is_remembered_from_another() -> None:
    first = [m.Detection("Box1", "Box", 1.0, 0.0, 0.9), m.Detection("Box2", "Box", 1.2, 0.0, 0.9)]
    known = remember(remember({}, first), [m.Detection("Box2", "Box", 1.25, 0.0, 0.9), m.Detection("Box3", "Box", 1.1, 0.2, 0.9)])
    assert sorted(known) == ["Box1", "Box2", "Box3"], "Box1, hidden from the second view, has not gone"
    assert known["Box2"].x == 1.25, "each at its latest sighting"


LOST = Path(__file__).with_name("hard_seed0_lost.json")
"""Trials 5, 25, 35, 40 and 47 of `srs bench fetch --world hard --trials 60 --seed 0`, which ours lost at 5c4d05b: the
clutter seen from one view only, a failed type dropped from every bearing and then an empty surface's grounding
sent back to where it had failed, a top grasp closed far off square to the box and dropped."""


def test_ours_grasps_the_trials_it_lost_to_forgotten_clutter_and_repeated_failures() -> None:
    lost = load_trials(LOST)
    outcomes = run_trials(lost, ["ours"])
    assert [o.trial for o in outcomes if not o.success] == [], [(o.trial, o.reason) for o in outcomes if not o.success]


def test_outcomes_are_kept_as_they_come_and_a_run_goes_on_where_it_stopped(trials: list, tmp_path: Path) -> None:
    path = tmp_path / "outcomes.jsonl"
    first = run_trials(trials[:2], ["ours", "naive"], 20, until=0.0)
    assert first == [], "past its time a run begins no trial"
    first = run_trials(trials[:1], ["ours", "naive"], 20, record=lambda o: append_outcome(o, path))
    assert load_outcomes(path) == first
    with path.open("ab") as f:
        f.write(b'{"trial": 1, "env"')  # a kill in the middle of a line
    new: list = []
    both = run_trials(trials[:2], ["ours", "naive"], 20, done=load_outcomes(path), record=new.append)
    assert both[:2] == first and [o.trial for o in new] == [trials[1].index] * 2, "only the trial not finished runs"


def test_a_grounding_whose_region_the_failed_bearings_emptied_is_no_grounding_not_a_crash() -> None:
    """Trials 62 and 122 of `--trials 300 --seed 0` stopped the run at bc918e6: the bearings closed after failed grasps
    left a type p* but an empty region, and entering it raised. That type now gives no grounding and the next is tried."""
    outcomes = run_trials(load_trials(Path(__file__).with_name("hard_seed0_empty_region.json")), ["ours"])
    assert [o.trial for o in outcomes] == [62, 122] and all(o.reason for o in outcomes)


def _as_decided(outcomes: list) -> list:
    """Outcomes without what the wall clock decides (grounding times), the person gap to 1e-9 (runs in other
    processes differ there by 1e-13), in trial then method order."""
    return sorted((replace(o, ground_s=len(o.ground_s), closest_person=None if o.closest_person is None else round(o.closest_person, 9))
                   for o in outcomes), key=lambda o: (o.trial, METHODS.index(o.method)))


def test_jobs_run_the_trials_in_worker_processes_as_one_process_does(trials: list, tmp_path: Path) -> None:
    path, outcomes = tmp_path / "trials.json", tmp_path / "outcomes.jsonl"
    save_trials(trials[:2], path)
    result = CliRunner().invoke(bench_fetch, ["--world", "hard", "--trials-file", str(path), "--samples", "20", "--jobs", "2", "--outcomes", str(outcomes)])
    assert result.exit_code == 0, result.output
    assert "2/2 trials" in result.output and "ETA" in result.output, "a progress line per trial where the output is no terminal"
    assert json.loads(result.output.strip().splitlines()[-1])["trials"] == 2
    assert _as_decided(load_outcomes(outcomes)) == _as_decided(run_trials(trials[:2], METHODS, 20))


def test_summarise_prints_the_figures_of_an_outcomes_file_without_running_a_trial(trials: list, tmp_path: Path) -> None:
    path = tmp_path / "outcomes.jsonl"
    ran = run_trials(trials[:1], METHODS, 20)
    for o in [*ran, *ran[:2], replace(ran[0], trial=7)]:  # trial 0 twice over in part (two runs on one file), trial 7 begun only
        append_outcome(o, path)
    before = path.read_bytes()
    result = CliRunner().invoke(bench_fetch, ["--world", "hard", "--summarise", "--outcomes", str(path)])
    assert result.exit_code == 0, result.output
    last = json.loads(result.output.strip().splitlines()[-1])
    assert last["trials"] == 1 and all(by_env["all"]["trials"] == 1 for by_env in last["methods"].values())
    assert "srs bench fetch: 1 trials" in result.output and "placing" not in result.output and "running" not in result.output
    assert path.read_bytes() == before
    missing = CliRunner().invoke(bench_fetch, ["--summarise"])
    assert missing.exit_code == 2 and "--outcomes FILE" in missing.output and "Traceback" not in missing.output


def test_the_progress_line_gives_the_eta_from_this_sessions_pace() -> None:
    assert progress_line(12, 300, 10, 100.0) == "12/300 trials, 1m40s elapsed, ETA 48m00s"
    assert progress_line(150, 300, 50, 3600.0) == "150/300 trials, 1h00m elapsed, ETA 3h00m"
    assert progress_line(5, 300, 0, 1.0).endswith("ETA unknown")


REPEAT = Path(__file__).with_name("hard_seed0_repeat.json")
"""Trials 12 and 15 of `srs bench fetch --world hard --trials 300 --seed 0` (ipa-kitchen): 12 re-grounds 12 times
with people walking; run a second time in the same simulator at 30fa9c1 it reached in 29.7 s of sim time instead of
33.7 s, its people's walks shifted by the wall-clock time between the two runs."""


def test_a_trial_gives_the_same_outcome_alone_and_after_others_in_one_simulator() -> None:
    def sans_wall_time(o: Outcome) -> Outcome:
        return replace(o, ground_s=())

    first, second = load_trials(REPEAT)
    alone = {}
    for t in (first, second):
        sim = Simulation()
        try:
            alone[t.index] = sans_wall_time(run_trial(sim, t, "ours", 1000))
        finally:
            sim.close()
    sim = Simulation()
    try:
        after = [sans_wall_time(run_trial(sim, t, "ours", 1000)) for t in (second, first, first)]
    finally:
        sim.close()
    assert after == [alone[second.index], alone[first.index], alone[first.index]]
    assert first.people and alone[first.index].regroundings > 0, "a trial with people walking and re-groundings"


def test_methods_runs_and_summarises_only_the_methods_named(trials: list, tmp_path: Path) -> None:
    path, outcomes = tmp_path / "trials.json", tmp_path / "outcomes.jsonl"
    save_trials(trials[:1], path)
    result = CliRunner().invoke(bench_fetch, ["--world", "hard", "--trials-file", str(path), "--methods", "naive,ours", "--outcomes", str(outcomes)])
    assert result.exit_code == 0, result.output
    assert sorted(json.loads(result.output.strip().splitlines()[-1])["methods"]) == ["naive", "ours"]
    assert sorted(o.method for o in load_outcomes(outcomes)) == ["naive", "ours"], "no other method ran"
    summary = CliRunner().invoke(bench_fetch, ["--world", "hard", "--summarise", "--outcomes", str(outcomes), "--methods", "ours"])
    assert summary.exit_code == 0, summary.output
    assert list(json.loads(summary.output.strip().splitlines()[-1])["methods"]) == ["ours"]
    wrong = CliRunner().invoke(bench_fetch, ["--world", "hard", "--trials-file", str(path), "--methods", "ours,circle"])
    assert wrong.exit_code == 2 and "circle" in wrong.output and "ours-pose, srs" in wrong.output and "Traceback" not in wrong.output
