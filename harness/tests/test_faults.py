"""Faults during a fetch, with the system as `srs up` runs it (launcher, router and every service their own
processes, a paced simulator) and parts killed for real (kill -9) mid-fetch: the coordinator's durable journal
and the base stopped while nobody coordinates it, the queue kept across a restart, the simulator's restart
noticed, and the bench's core."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import psutil
import pytest

from harness.faults import DRIVE_DELAY_S, PARTS, TASK_S, System, bench_faults, run_part
from shared.messages.coordinator import QueueReply, QueueRequest, StartReply, StartRequest, TaskRequest, TaskStatus
from shared.testing import until


@pytest.fixture(scope="module")
def system(tmp_path_factory) -> Iterator[System]:
    """The system; a restarted simulator comes back with the task's scenario loaded (robot at its start)."""
    s = System(tmp_path_factory.mktemp("faults"))
    try:
        s.start()
        yield s
    finally:
        s.stop()


@pytest.fixture(scope="module")
def forgetful(tmp_path_factory) -> Iterator[System]:
    """The system with a simulator that comes back with no world at all."""
    s = System(tmp_path_factory.mktemp("forgetful"), scenario="")
    try:
        s.start()
        yield s
    finally:
        s.stop()


def status(system: System, task_id: str) -> TaskStatus:
    return system.call("coordinator", "status", TaskRequest(task_id), TaskStatus)



def test_a_killed_coordinator_stops_the_base_and_its_successor_takes_the_task_up(system: System) -> None:
    row = run_part(system, "coordinator")
    assert row.base_stopped_s is not None and row.base_stopped_s < 1.0
    assert row.outcome == "succeeded" and row.resumes == 1, row
    steps = status(system, row.task_id).steps
    assert [s.index for s in steps] == list(range(1, len(steps) + 1))  # the journal goes on where it was
    assert steps[0].call == "sim.reset" and steps[-1].call == "kb.update"
    saved = json.loads((system.root / "coordinator" / "tasks" / f"{row.task_id}.json").read_text())
    assert saved["status"]["state"] == "succeeded" and len(saved["status"]["steps"]) == len(steps)
    # an ended task is answered for by the next coordinator too
    old = system.kill("coordinator")
    system.back("coordinator", old, 1e12)
    again = status(system, row.task_id)
    assert again.state == "succeeded" and again.result is not None and len(again.steps) == len(steps)


def test_a_coordinator_stopped_cleanly_leaves_its_task_to_its_successor(system: System) -> None:
    """SIGTERM mid-drive (as the launcher stops a service): the base is stopped, the task saved interrupted with its
    last step rather than preempted, and the next coordinator takes it up to the end."""
    row = run_part(system, "coordinator-stop")
    assert row.base_stopped_s is not None and row.base_stopped_s < 1.0
    assert row.outcome == "succeeded" and row.resumes == 1, row
    left = system.wait_event(lambda e: e.task_id == row.task_id and e.kind == "task" and e.state == "interrupted", 1.0)
    done = status(system, row.task_id)
    assert done.interrupted.startswith("the coordinator stopped after step "), done.interrupted
    last = int(done.interrupted.split()[5])  # the step before the drive it cut short
    assert left.seq > 0 and [s.index for s in done.steps] == list(range(1, len(done.steps) + 1))
    assert done.steps[last].call == "sim.stop"  # the stopping coordinator stopped the base, then left
    calls = [s.call for s in done.steps[last + 1:]]
    assert calls[0] == "planner.plan" and "sim.navigate" in calls and calls[-1] == "kb.update", calls
    shown = subprocess.run([sys.executable, "-m", "shared.cli", "status", "--connect", system.endpoint, "--service", "coordinator"],
                           capture_output=True, text=True, timeout=60, env={**os.environ, "COLUMNS": "400"})
    assert f"coordinator: task {row.task_id} succeeded (MilkBox0), taken up after: the coordinator stopped after step {last} (" \
        in shown.stdout, shown.stdout


def test_a_paused_task_stays_paused_across_a_clean_stop_and_a_cancel_stays_a_cancel(system: System) -> None:
    """Across a clean stop a paused task stays paused, srs queue shows what stopped it under it (as srs status does),
    and a cancel then stays a cancel."""
    first = system.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2"), StartReply).task_id
    system.wait_event(lambda e: e.task_id == first and e.kind == "enter" and e.path.endswith("/MOVE"), 60.0)
    assert system.call("coordinator", "pause", TaskRequest(first), TaskStatus).state == "paused"
    queued = system.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2"), StartReply).task_id
    old = system.kill("coordinator", signal.SIGTERM)
    system.back("coordinator", old, time.monotonic() + 60)
    held = until(lambda: system.status(first), 30, "the paused task answered for")
    assert held.state == "paused" and held.resumes == 1 and held.result is None, held
    assert held.interrupted.startswith("the coordinator stopped after step "), held.interrupted
    assert queue(system) == [(first, "paused"), (queued, "queued")]
    shown = subprocess.run([sys.executable, "-m", "shared.cli", "queue", "--connect", system.endpoint], capture_output=True,
                           text=True, timeout=60, env={**os.environ, "COLUMNS": "400"})
    row = next(line for line in shown.stdout.splitlines() if first in line)  # srs queue says what srs status says
    assert f"paused, taken up after: {held.interrupted}" in row, shown.stdout
    cancelled = system.call("coordinator", "cancel", TaskRequest(first), TaskStatus)
    assert cancelled.state == "preempted" and cancelled.result is not None and cancelled.result.reason == "cancelled"
    assert system.call("coordinator", "cancel", TaskRequest(queued), TaskStatus).state == "preempted"


def test_a_coordinator_killed_between_the_grasp_and_telling_the_kb_goes_on_from_the_object_in_hand(system: System) -> None:
    """Paused as it grasps, the task holds before telling the KB; killed there, the next coordinator finds the
    object in the gripper, tells the KB, and the plan goes on from the tray instead of grasping again."""
    task = system.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2"), StartReply).task_id
    system.wait_event(lambda e: e.task_id == task and e.kind == "enter" and e.path.endswith("/GRASP"), 60.0)
    system.call("coordinator", "pause", TaskRequest(task), TaskStatus)
    held = until(lambda: (s := status(system, task)).steps[-1].call == "sim.grasp" and s, 30.0, "the grasp done, the task held")
    assert held.state == "paused" and held.steps[-1].ok
    system.back("coordinator", system.kill("coordinator"), time.monotonic() + 60)
    taken_up = status(system, task)
    assert taken_up.state == "paused" and taken_up.resumes == 1
    system.call("coordinator", "resume", TaskRequest(task), TaskStatus)
    done = until(lambda: (s := status(system, task)).result is not None and s, 120.0, "the task's end")
    assert done.result.outcome == "succeeded", done.result.reason
    calls = [s.call for s in done.steps]
    assert calls.count("sim.grasp") == 1 and "sim.put_on_tray" in calls


def test_srs_fetch_rides_out_a_coordinator_restart(system: System) -> None:
    proc = subprocess.Popen([sys.executable, "-m", "shared.cli", "fetch", "MilkBox0", "--env", "ipa-kitchen", "--scenario", "exp2", "--connect",
                             system.endpoint], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "COLUMNS": "200"})
    try:
        system.wait_event(lambda e: e.kind == "enter" and e.path.endswith("/MOVE"), 60.0)
        system.back("coordinator", system.kill("coordinator"), time.monotonic() + 60)
        out, _ = proc.communicate(timeout=180)
    finally:
        proc.kill()
    assert proc.returncode == 0 and "fetch MilkBox0: succeeded" in out, out


def queue(system: System) -> list[tuple[str, str]]:
    return [(t.task_id, t.state) for t in system.call("coordinator", "queue", QueueRequest(), QueueReply).tasks]


def test_a_killed_coordinator_keeps_its_queue(system: System) -> None:
    first = system.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2"), StartReply).task_id
    system.call("coordinator", "pause", TaskRequest(first), TaskStatus)  # holds it busy while we look
    second, third = (system.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2"), StartReply) for _ in range(2))
    assert (second.queue_position, third.queue_position) == (1, 2)
    saved = json.loads((system.root / "coordinator" / "tasks" / f"{third.task_id}.json").read_text())
    assert saved["status"]["state"] == "queued"
    system.back("coordinator", system.kill("coordinator"), time.monotonic() + 60)
    assert until(lambda: system.status(first) is not None, 30)
    assert status(system, first).state == "paused"  # taken up as it was
    assert [(status(system, t.task_id).state, status(system, t.task_id).queue_position) for t in (second, third)] == \
        [("queued", 1), ("queued", 2)]
    assert queue(system) == [(first, "paused"), (second.task_id, "queued"), (third.task_id, "queued")]
    assert system.call("coordinator", "cancel", TaskRequest(first), TaskStatus).state == "preempted"
    assert until(lambda: getattr(system.status(second.task_id), "state", "") == "running", 30)  # the next in line starts
    assert status(system, third.task_id).queue_position == 1
    for task in (third.task_id, second.task_id):
        assert system.call("coordinator", "cancel", TaskRequest(task), TaskStatus).state == "preempted"
    assert queue(system) == []


def test_a_restarted_simulator_is_noticed_and_the_task_localises_again(system: System) -> None:
    row = run_part(system, "sim")
    assert row.outcome == "succeeded" and row.resumes >= 1, row
    steps = status(system, row.task_id).steps
    noticed = next(i for i, s in enumerate(steps) if s.call == "sim.state" and "the simulator restarted" in s.reason)
    after = [s.call for s in steps[noticed + 1:] if s.call != "sim.stop"]  # the drive cut short is stopped first
    assert after[0] == "planner.plan" and "sim.localise" in after and "sim.detect" in after


@pytest.fixture(scope="module")
def slow(tmp_path_factory) -> Iterator[System]:
    """The system with the simulator paced at SLOW_PACE: a drive lasts many seconds of wall time."""
    s = System(tmp_path_factory.mktemp("slow"), pace=SLOW_PACE)
    try:
        s.start()
        yield s
    finally:
        s.stop()


SLOW_PACE = 1.0


def test_a_simulator_killed_mid_drive_is_noticed_as_it_comes_back_not_when_the_drive_would_have_ended(slow: System) -> None:
    """kill -9 the simulator DRIVE_DELAY_S into a long drive: its token's departure wakes the task, which waits for
    the simulator's return (its new boot) and localises again at once, long before the old drive would have
    ended; the drive after it, from the same start, tells how long the old one had to go."""
    task = slow.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2"), StartReply).task_id
    slow.wait_event(lambda e: e.task_id == task and e.kind == "enter" and e.path.endswith("/MOVE"), 60.0)
    time.sleep(DRIVE_DELAY_S)
    t_kill = time.monotonic()
    back = slow.back("sim", slow.kill("sim"), t_kill + 60.0)
    noticed = slow.wait_event(lambda e: e.task_id == task and e.kind == "step" and e.step is not None
                              and e.step.call == "sim.state" and "the simulator restarted" in e.step.reason, 60.0)
    reacted_s, restart_s = slow.heard_at(noticed) - t_kill, back - t_kill
    done = until(lambda: (s := status(slow, task)).result is not None and s, TASK_S, "the task's end")
    assert done.result.outcome == "succeeded", done.result.reason
    assert noticed.step is not None
    after = [s for s in done.steps[noticed.step.index:] if s.call != "sim.stop"]
    assert after[0].call == "planner.plan" and "sim.localise" in [s.call for s in after]
    drive_s = next(s.duration_s for s in after if s.call == "sim.navigate") / SLOW_PACE  # wall seconds of a whole drive
    remaining_s = drive_s - DRIVE_DELAY_S
    assert reacted_s < min(restart_s + 2.0, remaining_s / 2), (reacted_s, restart_s, remaining_s)
    assert done.interrupted.startswith("the simulator restarted (boot "), done.interrupted


def test_a_simulator_restarted_after_the_grasp_fails_the_task_with_the_reason(system: System) -> None:
    row = run_part(system, "sim", when=lambda e: e.kind == "step" and e.step is not None and e.step.call == "sim.put_on_tray")
    assert row.outcome == "failed" and "MilkBox0 is no longer on the tray" in row.reason, row


def test_a_simulator_that_lost_its_world_fails_the_task_with_the_reason(forgetful: System) -> None:
    row = run_part(forgetful, "sim")
    assert row.outcome == "failed" and "the simulator restarted" in row.reason and "no scenario loaded" in row.reason, row


def test_after_the_launcher_is_killed_the_task_is_reported_interrupted_with_its_last_step(forgetful: System) -> None:
    row = run_part(forgetful, "launcher")
    assert row.outcome == "interrupted", row
    # its orphaned coordinator stops cleanly if it can within its grace (and says so), else it is found crashed
    assert row.reason.startswith(("the coordinator restarted", "the coordinator stopped")), row
    assert "no scenario loaded" in row.reason and "after step" in row.reason


@pytest.mark.slow
def test_bench_core_runs_the_baseline_and_killed_parts_end_to_end(tmp_path: Path) -> None:
    figures = bench_faults(tmp_path, parts=("grounding-grasp", "recorder"))
    rows = {r["part"]: r for r in figures["rows"]}
    assert set(rows) == {"none", "grounding-grasp", "recorder"} and set(PARTS) >= set(rows) - {"none"}
    assert all(r["outcome"] == "succeeded" for r in rows.values()) and figures["target_met"]
    assert rows["grounding-grasp"]["restart_s"] > 0 and figures["baseline_s"] > 0
    for quiet in ("none", "grounding-grasp"):  # nothing lost while the recorder runs, and the log agrees
        assert rows[quiet]["records_lost"] == 0 and rows[quiet]["extra"]["coordinator_records_missing"] == 0
    # killed just after a call, the recorder may lose that call's records: its successor counts every one lost
    killed = rows["recorder"]
    assert killed["records_lost"] >= killed["extra"]["coordinator_records_missing"]


def test_after_srs_up_is_stopped_and_started_again_a_task_whose_world_is_gone_is_reported_interrupted_with_its_last_step(forgetful: System) -> None:
    """`srs up` stopped (SIGTERM, as Ctrl-C: the launcher stops every service cleanly) mid-drive, then started again with a
    simulator that comes back empty: the task left by the stopping coordinator is reported, not lost."""
    row = run_part(forgetful, "launcher", sig=signal.SIGTERM)
    assert row.outcome == "interrupted", row
    assert row.reason.startswith("the coordinator stopped and the simulator's world was lost") and "after step" in row.reason, row
    assert status(forgetful, row.task_id).interrupted.startswith("the coordinator stopped after step ")


def _held_as_it_restarts(system: System, name: str, deadline: float) -> int:
    """The pid of `name`'s next process under the launcher, SIGSTOPped as soon as it appears (long before it loads
    its world and declares its token): a service that is restarting, and slow to come back."""
    old = system.pid(name)
    while time.monotonic() < deadline:
        if (pid := system.pid(name)) not in (None, old):
            os.kill(pid, signal.SIGSTOP)
            return pid
        time.sleep(0.005)
    raise TimeoutError(f"{name} was not restarted")


def test_a_cancel_while_the_task_waits_for_a_restarting_simulator_is_acted_on_at_once(slow: System) -> None:
    """kill -9 the simulator mid-drive and hold its successor before it is back: the task waits for it (up to the
    client's 10 s); a user's cancel meanwhile ends the task preempted at once, not after that wait."""
    task = slow.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2"), StartReply).task_id
    slow.wait_event(lambda e: e.task_id == task and e.kind == "enter" and e.path.endswith("/MOVE"), 60.0)
    time.sleep(DRIVE_DELAY_S)
    old = slow.kill("sim")
    held = _held_as_it_restarts(slow, "sim", time.monotonic() + 30.0)
    try:
        assert slow.pid("sim") == held and old != held
        time.sleep(1.0)  # the task noticed the departure and waits for the simulator's return
        t0 = time.monotonic()
        cancelled = slow.call("coordinator", "cancel", TaskRequest(task), TaskStatus, timeout=30.0)
        took_s = time.monotonic() - t0
    finally:
        os.kill(held, signal.SIGCONT)
    assert cancelled.state == "preempted" and cancelled.result is not None, cancelled
    assert cancelled.result.reason == "cancelled" and took_s < 1.5, (cancelled.result.reason, took_s)
    slow.back("sim", old, time.monotonic() + 60.0)


def _cut_links(system: System, name: str) -> int:
    """Cut service `name`'s TCP links to the router for real (`ss -K` destroys its sockets, as a lost network would):
    the same process reconnects, with its world and boot. How many links were cut."""
    pid = system.pid(name)
    assert pid is not None
    port = int(system.endpoint.rsplit(":", 1)[1])
    links = [c for c in psutil.Process(pid).net_connections("tcp") if c.raddr and c.raddr.port == port]
    for c in links:
        subprocess.run(["ss", "-K", "-t", "src", f"{c.laddr.ip}:{c.laddr.port}", "dst", f"{c.raddr.ip}:{c.raddr.port}"],
                       check=True, capture_output=True, timeout=10)
    return len(links)


def test_a_lost_link_to_the_simulator_mid_drive_asks_again_rather_than_waiting_out_the_call(slow: System) -> None:
    """The simulator's link to the router cut mid-drive (its token flaps; the same simulator, same boot, comes back):
    the drive's call is lost with the link, so the task stops what is left of the drive and asks for it again at
    once, and the fetch goes on to the end, not failing (or waiting the sim call's 60 s) and not re-planning."""
    task = slow.call("coordinator", "start", StartRequest("MilkBox0", scenario="exp2"), StartReply).task_id
    slow.wait_event(lambda e: e.task_id == task and e.kind == "enter" and e.path.endswith("/MOVE"), 60.0)
    time.sleep(DRIVE_DELAY_S)
    pid = slow.pid("sim")
    t_cut = time.monotonic()
    assert _cut_links(slow, "sim") >= 1
    asked = slow.wait_event(lambda e: e.task_id == task and e.kind == "step" and e.step is not None
                            and e.step.call == "sim.navigate" and "the link to the simulator was lost" in e.step.reason, 60.0)
    asked_s = slow.heard_at(asked) - t_cut
    done = until(lambda: (s := status(slow, task)).result is not None and s, TASK_S, "the task's end")
    assert done.result.outcome == "succeeded", done.result.reason
    assert slow.pid("sim") == pid and done.resumes == 0 and not done.interrupted, done  # no restart: the same world
    assert asked.step is not None
    after = [s.call for s in done.steps[asked.step.index:]]
    assert after[:2] == ["sim.stop", "sim.navigate"], after  # what was left of the drive stopped, the drive asked again
    assert asked_s < 15.0, asked_s
