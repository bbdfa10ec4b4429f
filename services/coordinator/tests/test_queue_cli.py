"""`srs queue` as a user runs it: the robot's running (here paused) task and the one queued behind it as a table,
and one-line errors for a robot that has no coordinator, a system without coordinators and no system at all."""

from __future__ import annotations

import os
import subprocess
import sys

from services.coordinator.tests.conftest import System
from shared.messages.coordinator import StartReply, StartRequest, TaskRequest, TaskStatus
from shared.testing import free_port, running_router


def srs_queue(endpoint: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "shared.cli", "queue", *args, "--connect", endpoint], capture_output=True,
                          text=True, timeout=60, env={**os.environ, "COLUMNS": "200"})


def test_queue_lists_the_running_task_then_the_queued_ones(system: System) -> None:
    start = StartRequest("MilkBox0", env="ipa-kitchen")
    busy = system.client.call("coordinator", "start", start, StartReply).task_id
    system.client.call("coordinator", "pause", TaskRequest(busy), TaskStatus)
    waiting = system.client.call("coordinator", "start", start, StartReply)
    try:
        assert waiting.queue_position == 1
        shown = srs_queue(system.endpoint)
        assert shown.returncode == 0, shown.stdout + shown.stderr
        rows = [line for line in shown.stdout.splitlines() if busy in line or waiting.task_id in line]
        assert len(rows) == 2 and busy in rows[0] and waiting.task_id in rows[1], shown.stdout
        assert "now" in rows[0] and "paused" in rows[0] and "queued" in rows[1] and "MilkBox0" in rows[1]
        assert "(home)" in rows[0]
        other = srs_queue(system.endpoint, "--robot", "r9")
        assert other.returncode == 1 and "robot 'r9' has no coordinator running" in other.stderr
        assert "Traceback" not in other.stdout + other.stderr and len(other.stderr.strip().splitlines()) == 1
    finally:
        for task in (waiting.task_id, busy):
            system.client.call("coordinator", "cancel", TaskRequest(task), TaskStatus, timeout=30)
    idle = srs_queue(system.endpoint)
    assert idle.returncode == 0 and "idle" in idle.stdout and busy not in idle.stdout


def test_queue_says_in_one_line_when_nothing_runs() -> None:
    with running_router() as endpoint:
        none = srs_queue(endpoint)
    assert none.returncode == 1 and "no coordinator is running" in none.stderr and "Traceback" not in none.stderr
    gone = srs_queue(f"tcp/127.0.0.1:{free_port()}")
    assert gone.returncode == 1 and "no Zenoh router" in gone.stderr and len(gone.stderr.strip().splitlines()) == 1
