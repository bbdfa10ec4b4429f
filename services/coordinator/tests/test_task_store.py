"""The coordinator's durable journal on disk: a record comes back as it was saved, a torn or foreign file is
passed over (never taken for a task), and only the newest records are kept."""

from __future__ import annotations

import os

from services.coordinator.journal import Findings
from services.coordinator.task_store import TaskRecord, TaskStore
from shared.messages.coordinator import StartRequest, StepRecord, TaskStatus


def record(task_id: str, steps: int = 2) -> TaskRecord:
    status = TaskStatus(task_id, "MilkBox0", 0, "running", "TASK/FETCH/PLAN",
                        [StepRecord(i + 1, "TASK/FETCH/PLAN", "planner.plan", "plan fetch(MilkBox0)", True, "", 0.0) for i in range(steps)])
    return TaskRecord(request=StartRequest("MilkBox0", scenario="exp2"), status=status, findings=Findings(workspaces=["Table0"]),
                      counts={"replans": 1, "regroundings": 0, "grasp_attempts": 0}, sim_boot="abc", seq=7)


def test_a_saved_task_comes_back_as_it_was(tmp_path):
    store = TaskStore(tmp_path / "tasks", keep=10)
    store.save(record("t1", steps=1))
    store.save(record("t1", steps=3))  # rewritten in place, never appended
    (got,) = store.load()
    assert got == record("t1", steps=3) and got.findings.workspaces == ["Table0"]
    assert not list((tmp_path / "tasks").glob("*.tmp"))


def test_a_torn_or_foreign_file_is_passed_over(tmp_path):
    store = TaskStore(tmp_path / "tasks", keep=10)
    store.save(record("good"))
    (tmp_path / "tasks" / "torn.json").write_bytes(b'{"request": {"obj": "Milk')
    (tmp_path / "tasks" / "other.json").write_text('{"hello": 1}')
    (tmp_path / "tasks" / "half.tmp").write_text("{")
    assert [r.status.task_id for r in store.load()] == ["good"]


def test_only_the_newest_records_are_kept(tmp_path):
    store = TaskStore(tmp_path / "tasks", keep=3)
    for i in range(5):
        store.save(record(f"t{i}"))
        os.utime(tmp_path / "tasks" / f"t{i}.json", ns=(i * 10**9, i * 10**9))
    store.prune()
    assert [r.status.task_id for r in store.load()] == ["t2", "t3", "t4"]
