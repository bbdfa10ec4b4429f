"""Locate the IPC benchmark tasks (pyperplan's tree) that sit beside the repo in shared/benchmarks/pddl."""

from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
IPC_DIR = REPO_ROOT.parent / "shared" / "benchmarks" / "pddl"


def ipc_dir() -> Path:
    """The benchmark directory; a clear error when the copy of shared/ beside the repo is missing."""
    if not IPC_DIR.is_dir():
        raise FileNotFoundError(f"IPC benchmark tasks not found at {IPC_DIR} (expected shared/ beside the repo)")
    return IPC_DIR


def task_paths(domain: str, numbers: list[int]) -> list[tuple[Path, Path]]:
    """(domain file, problem file) for the given task numbers of one IPC domain."""
    base = ipc_dir() / domain
    return [(base / "domain.pddl", base / f"task{n:02d}.pddl") for n in numbers]
