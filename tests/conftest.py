"""The whole set as separate OS processes for the end-to-end tests, once per module: the launcher (router,
recorder and every service but the simulator, on a free port with a temp data root) and the simulator started
on its own, so that a test can stop it and stand a replay in for it. Everything is stopped afterwards."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
import zenoh

from shared.launcher.registry import DEFAULT_REGISTRY, load_registry
from shared.testing import free_port, spawn_service, stop_process, wait_alive
from shared.zconfig import open_client

READY_S = 120.0


@dataclass
class FullSet:
    """The running set: its router, data root, log, and the simulator's own process."""

    endpoint: str
    data_root: Path
    log: Path
    sim: subprocess.Popen


def registry_without_sim(path: Path) -> Path:
    """A copy of the product's registry without the simulator, for the launcher to start."""
    entries = []
    for spec in load_registry(DEFAULT_REGISTRY, with_recorder=False):
        if spec.name != "sim":
            options = "".join(f"\n[service.options]\n{k} = {v!r}" for k, v in spec.options.items())
            entries.append(f'[[service]]\nname = "{spec.name}"\ntarget = "{spec.target}"{options}\n')
    path.write_text("\n".join(entries))
    return path


@pytest.fixture(scope="module")
def full_set(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FullSet]:
    root = tmp_path_factory.mktemp("srs-e2e")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    log = root / "logs" / "e2e.mcap"
    launcher = subprocess.Popen(
        [sys.executable, "-m", "shared.cli", "up", "--listen", endpoint, "--registry", str(registry_without_sim(root / "services.toml")),
         "--data-root", str(root), "--log", str(log), "--ready-timeout", str(READY_S)],
        start_new_session=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    sim = None
    try:
        wait_alive(endpoint, "recorder", READY_S)
        sim = spawn_service("sim", endpoint, data_root=root)
        for spec in load_registry(DEFAULT_REGISTRY):
            wait_alive(endpoint, spec.name, READY_S)
        yield FullSet(endpoint, root, log, sim)
    finally:
        if sim is not None:
            stop_process(sim)
        stop_process(launcher)


@pytest.fixture(scope="module")
def session(full_set: FullSet) -> Iterator[zenoh.Session]:
    """A client session on the set's router."""
    s = open_client(full_set.endpoint)
    yield s
    s.close()
