"""Locate the IPC benchmark tasks the peer suite and `srs bench planner` use; they ship inside the
repository (services/planner/benchmarks/ipc, origin and licence in its README)."""

from __future__ import annotations

import re
from pathlib import Path

IPC_DIR = Path(__file__).resolve().parent / "benchmarks" / "ipc"
TASK_FILE = re.compile(r"task(\d+)\.pddl")
PYPERPLAN_DOMAINS = frozenset({"blocks", "depot", "elevators", "gripper", "logistics", "miconic", "movie", "rovers", "satellite", "zenotravel"})
"""The first ten domains, from pyperplan's tree; the others come from Fast Downward's benchmark collection."""


def ipc_dir() -> Path:
    """The benchmark directory; a clear error if an installation left it out."""
    if not IPC_DIR.is_dir():
        raise FileNotFoundError(f"IPC benchmark tasks not found at {IPC_DIR}")
    return IPC_DIR


def domain_file(base: Path, number: int) -> Path:
    """The domain file of one task: `domainNN.pddl` where a domain has one per task (airport,
    psr-small ...), else the shared `domain.pddl`."""
    own = base / f"domain{number:02d}.pddl"
    return own if own.is_file() else base / "domain.pddl"


def task_numbers(domain: str) -> list[int]:
    """The task numbers shipped for one IPC domain, ascending."""
    return sorted(int(m.group(1)) for p in (ipc_dir() / domain).iterdir() if (m := TASK_FILE.fullmatch(p.name)))


def task_paths(domain: str, numbers: list[int]) -> list[tuple[Path, Path]]:
    """(domain file, problem file) for the given task numbers of one IPC domain."""
    base = ipc_dir() / domain
    return [(domain_file(base, n), base / f"task{n:02d}.pddl") for n in numbers]


def domains() -> list[str]:
    """The IPC domains shipped, sorted."""
    return sorted(p.name for p in ipc_dir().iterdir() if p.is_dir() and any(TASK_FILE.fullmatch(f.name) for f in p.iterdir()))
