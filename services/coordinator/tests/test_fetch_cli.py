"""`srs fetch` as a user runs it, against the real services: live steps, the summary, the exit code, Ctrl-C."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

from services.coordinator.tests.conftest import System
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
