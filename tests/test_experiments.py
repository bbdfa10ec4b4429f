"""The thesis's three experiments end to end with every process running (thesis Ch. 6): each experiment's outcome
and the structure of its results, `srs demo` on its own set and against a running one, the demo's log
replayed with --verify, and a coordinator run with the log standing in for the simulator."""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import shapely
import zenoh
from rich.console import Console

from harness.experiments.mission import ExperimentRun, run_experiment
from harness.experiments.thesis import EXPERIMENTS
from shared.profile import load_profile
from shared.testing import free_port, stop_process, wait_alive
from tests.conftest import FullSet

E = 0.02 + 0.005
BAND_TOLERANCE = 0.015  # the thesis prints its band rounded to the plateau ring r_c ± p; R > R(L) is r_c ± (s − e)
POSE_TOLERANCE = 0.06  # docs/design.md §2.3: the three Ch. 6 experiments land within 6 cm
PNG = b"\x89PNG\r\n\x1a\n"


def srs(*args: str, timeout: float = 240.0) -> subprocess.CompletedProcess:
    """Run an `srs` command to its end, output captured."""
    return subprocess.run([sys.executable, "-m", "shared.cli", *args], check=False, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "COLUMNS": "200"}, stdin=subprocess.DEVNULL)


def quiet() -> Console:
    """A console whose output is kept, not shown."""
    return Console(file=io.StringIO(), width=200)


@pytest.fixture(scope="module")
def runs(full_set: FullSet, session: zenoh.Session) -> dict[int, ExperimentRun]:
    """The three experiments, each run into the region and to the exact pose, on the module's set."""
    return {n: run_experiment(session, EXPERIMENTS[n], quiet()) for n in sorted(EXPERIMENTS)}


@pytest.fixture(scope="module")
def demo_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`srs demo --experiment all` as `make demo` runs it: its own whole set, closed log, one picture each."""
    root = tmp_path_factory.mktemp("demo")
    done = srs("demo", "--experiment", "all", "--listen", f"tcp/127.0.0.1:{free_port()}", "--data-root", str(root))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "every object on the tray" in done.stdout
    for n in EXPERIMENTS:
        assert (root / "demo" / f"exp{n}.png").read_bytes().startswith(PNG)
        assert f"experiment {n}: " in done.stdout
    logs = sorted((root / "logs").glob("demo-*.mcap"))
    assert len(logs) == 1 and f"log: {logs[0]}" in done.stdout.replace("\n", "")
    return logs[0]


def test_the_demo_log_replays_with_no_mismatch_on_the_deterministic_services(full_set: FullSet, demo_log: Path,
                                                                             runs: dict[int, ExperimentRun]) -> None:
    """Against a set that ran six fetches before (`runs`): its KB's version counter is far past the demo's, and
    verify compares versions relative to each service's first, so the log still matches."""
    assert runs  # the live KB has a history of its own
    done = srs("replay", str(demo_log), "--verify", "--skip", "sim", "--skip", "coordinator", "--connect", full_set.endpoint)
    verdicts = [line for line in done.stderr.splitlines() if line.startswith(("ok ", "MISMATCH ")) or "mismatches" in line]
    assert done.returncode == 0 and ", 0 mismatches" in done.stderr, "\n".join(verdicts) or done.stderr
    for service in ("kb", "planner", "grounding-grasp", "grounding-scan"):
        assert f"srs/v1/{service}/" in done.stderr, service


@pytest.mark.parametrize("number", sorted(EXPERIMENTS))
def test_each_experiment_puts_its_object_on_the_tray_as_the_thesis_grounds_it(runs: dict[int, ExperimentRun], number: int) -> None:
    run = runs[number]
    exp, result = run.experiment, run.region.result
    assert run.region.on_tray and run.pose.on_tray, (run.region.result.reason, run.pose.result.reason)
    found = result.found_from
    assert found is not None and math.dist((found.x, found.y), (exp.search_pose.x, exp.search_pose.y)) < 0.01
    assert found in result.scan_poses
    live = result.groundings[0]
    layer = load_profile("sim").layer_at(live.object.z)
    assert layer.r_c - layer.support < live.band[0] < live.band[1] < layer.r_c + layer.support  # where the sim robot grasps
    assert pytest.approx(min(1.0, E / (layer.support - layer.plateau)), abs=1e-3) == live.RL
    cob3 = run.cob3
    assert cob3 is not None
    assert cob3.band == pytest.approx(exp.band, abs=BAND_TOLERANCE)
    assert math.dist((cob3.pose.x, cob3.pose.y), (exp.grounded_pose.x, exp.grounded_pose.y)) < POSE_TOLERANCE
    assert cob3.c == pytest.approx(exp.c, abs=0.01) and pytest.approx(exp.RL, abs=0.01) == cob3.RL
    assert result.reach_time_s < run.pose.result.reach_time_s
    region = shapely.union_all([shapely.Polygon(p[0], p[1:]) for p in live.region.coordinates()]).buffer(0.03)
    assert any(region.contains(shapely.Point(path[-1])) for path in run.region.trace.paths), "no drive ended in the region"
    assert run.pose.result.grasped_from is not None


def test_demo_runs_against_a_running_system_as_the_compose_task_does(full_set: FullSet, runs: dict[int, ExperimentRun],
                                                                      tmp_path: Path) -> None:
    done = srs("demo", "--experiment", "2", "--connect", full_set.endpoint, "--data-root", str(tmp_path))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "experiment 2: MilkBox0 (exp2)" in done.stdout and "every object on the tray" in done.stdout
    assert f"log: {full_set.log}" in done.stdout.replace("\n", "")
    assert (tmp_path / "demo" / "exp2.png").read_bytes().startswith(PNG)
    assert not (tmp_path / "demo" / "exp1.png").exists()


def test_the_coordinator_fetches_with_the_log_standing_in_for_the_simulator(full_set: FullSet, session: zenoh.Session,
                                                                            runs: dict[int, ExperimentRun], demo_log: Path) -> None:
    stop_process(full_set.sim)
    wait_alive(full_set.endpoint, "sim", 10.0, session, present=False)
    standin = subprocess.Popen([sys.executable, "-m", "shared.cli", "replay", str(demo_log), "--serve", "sim", "--connect", full_set.endpoint],
                               start_new_session=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_alive(full_set.endpoint, "sim", 60.0, session)
        replayed = {n: run_experiment(session, EXPERIMENTS[n], quiet()) for n in sorted(EXPERIMENTS)}  # the demo's order
        for n, run in replayed.items():
            assert run.on_tray, (run.region.result.reason, run.pose.result.reason)
            assert run.region.result.groundings[0].pose == runs[n].region.result.groundings[0].pose
    finally:
        assert stop_process(standin) in (0, -15)


def test_the_readme_results_table_is_what_the_experiments_give(runs: dict[int, ExperimentRun]) -> None:
    """The README's rows are the runs' figures, as harness.experiments.comparison.readme_row prints them."""
    from harness.experiments.comparison import readme_row

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    stale = [readme_row(run) for run in runs.values() if readme_row(run) not in readme.splitlines()]
    assert not stale, "README.md's results table is out of date; its rows should read:\n" + "\n".join(stale)
