"""`srs fetch` as a user runs it, against the real services: live steps, the summary, the exit code, Ctrl-C."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import msgspec

from services.coordinator.tests.conftest import System
from shared.environment import GraspableObject, Walker, load_scenario
from shared.geometry import Point2
from shared.messages.coordinator import TaskRequest, TaskStatus


def srs_fetch(system: System, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "shared.cli", "fetch", *args, "--connect", system.endpoint],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "COLUMNS": "200"})


def test_fetch_shows_the_steps_and_the_summary_and_exits_0(system: System) -> None:
    out, _ = srs_fetch(system, "MilkBox0", "--env", "ipa-kitchen", "--scenario", "exp1").communicate(timeout=120)
    assert "fetch MilkBox0: succeeded" in out, out
    for shown in ("ground(near, base_region(grasp(MilkBox0)))", "sim.deliver", "sim time", "re-groundings", "time to reach"):
        assert shown in out, shown


def test_fetch_of_an_object_the_map_lacks_exits_1_with_the_reason_before_anything_moves(system: System) -> None:
    before = list(system.faults.sim_calls)
    proc = srs_fetch(system, "Medicine0", "--env", "ipa-kitchen")
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert "has no object 'Medicine0'" in out and "Traceback" not in out
    assert system.faults.sim_calls == before


def test_ctrl_c_cancels_the_task(paced: System) -> None:
    earlier = {e.task_id for e in paced.events.events}
    proc = srs_fetch(paced, "MilkBox0", "--env", "ipa-kitchen", "--scenario", "exp2")
    moving = paced.events.wait_for(lambda e: e.task_id not in earlier and e.kind == "enter" and e.path.endswith("/MOVE"), 60.0)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 1
    assert "fetch MilkBox0: preempted" in out and "cancelled" in out
    r = paced.client.call("coordinator", "status", TaskRequest(moving.task_id), TaskStatus).result
    assert r is not None and r.outcome == "preempted" and r.reason == "cancelled"


def test_fetch_runs_a_scenario_file_for_the_sim_robot_and_shows_the_people_and_the_grasp_type(system: System, tmp_path: Path) -> None:
    """A hard-world scenario (clutter beside the milk, a person walking by) from a file, as `srs bench fetch
    --save-scenarios` writes them, grounded for the simulated robot with its sensor errors."""
    exp1 = load_scenario("exp1")
    walker = Walker("Anna", Point2.of([(-1.0, 1.2), (-1.0, -1.2)]), speed=0.5, start_s=10.0)
    box = GraspableObject("Box1", "Box", "Dishwasher0", -2.95, 0.38, 0.07, 0.07, 0.2)
    scenario = msgspec.structs.replace(exp1, name="hard-exp1", truth=[*exp1.truth, box], people=[walker], e_nav=0.04, e_obj=0.02)
    path = tmp_path / "hard-exp1.json"
    path.write_bytes(msgspec.json.encode(scenario))
    out, _ = srs_fetch(system, "MilkBox0", "--env", "ipa-kitchen", "--scenario-file", str(path), "--profile", "sim",
                       "--e-nav", "0.04", "--e-obj", "0.02").communicate(timeout=120)
    assert "fetch MilkBox0: succeeded" in out and "hard-exp1" in out, out
    assert "; for front" in out or "; for top" in out, "the grounding names the grasp type it was built for"
    assert "people re-groundings" in out and "closest person" in out
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    proc = srs_fetch(system, "MilkBox0", "--env", "ipa-kitchen", "--scenario-file", str(bad))
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1 and "cannot read a scenario from" in out and "Traceback" not in out
