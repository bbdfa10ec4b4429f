"""Helpers for tests that need real Zenoh: a router on a free loopback port, in-process services,
clients, and services spawned as OS processes (for kill -9 tests). Everything cleans up after itself."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from shared.launcher.registry import find, load_registry
from shared.liveliness import wait_alive
from shared.rpc import Client
from shared.service import Build, ServiceContext, open_service
from shared.zconfig import open_client, open_router


def until(pred: Callable[[], Any], timeout: float = 20.0, what: str = "condition", every: float = 0.1) -> Any:
    """What `pred` returns once it is truthy, asked every `every` seconds; AssertionError after `timeout`."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if got := pred():
            return got
        time.sleep(every)
    raise AssertionError(f"timed out waiting for {what}")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def running_router() -> Iterator[str]:
    """A Zenoh router in this process on a free loopback port; yields its endpoint."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    session = open_router(endpoint)
    try:
        yield endpoint
    finally:
        session.close()


def registered_build(name: str) -> Build:
    """The build function of service `name` as the launcher finds it (services/services.toml), so a service's
    tests can run another service without importing it."""
    return find(load_registry(), name).load()


@contextlib.contextmanager
def running_service(name: str, build: Build, endpoint: str, options: dict[str, str] | None = None,
                    data_root: Path | None = None) -> Iterator[ServiceContext]:
    """Serve `build` as service `name` in this process (state in a temp dir unless given)."""
    with contextlib.ExitStack() as stack:
        root = data_root or Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="srs-test-")))
        ctx = open_service(name, build, endpoint, options, root)
        stack.callback(ctx.close)
        wait_alive(endpoint, name, 10.0, ctx.session)
        yield ctx


@contextlib.contextmanager
def rpc_client(endpoint: str, caller: str = "test") -> Iterator[Client]:
    """A Client on its own session (exchanges not recorded)."""
    session = open_client(endpoint)
    try:
        yield Client(session, caller)
    finally:
        session.close()


def spawn_service(name: str, endpoint: str, options: dict[str, str] | None = None, registry: Path | None = None,
                  data_root: Path | None = None, instance: str | None = None) -> subprocess.Popen:
    """`srs serve NAME` as a child process (its own process group), connected to `endpoint`."""
    cmd = [sys.executable, "-m", "shared.cli", "serve", name, "--connect", endpoint]
    if instance is not None:
        cmd += ["--instance", instance]
    if registry is not None:
        cmd += ["--registry", str(registry)]
    if data_root is not None:
        cmd += ["--data-root", str(data_root)]
    for k, v in (options or {}).items():
        cmd += ["--option", f"{k}={v}"]
    return subprocess.Popen(cmd, start_new_session=True, stdin=subprocess.DEVNULL,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})


def stop_process(proc: subprocess.Popen, sig: int = signal.SIGTERM, timeout: float = 10.0) -> int:
    """Signal a spawned process group and reap it (SIGKILL if it outlives `timeout`)."""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode


@contextlib.contextmanager
def mounted_tmpfs(where: Path, size_mb: int) -> Iterator[Path]:
    """A tmpfs of `size_mb` MB of our own under `where` (root is available), unmounted afterwards; skips the
    test where mounting is not allowed."""
    import pytest

    mnt = where / "disk"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_mb}m", "tmpfs", str(mnt)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def fill_disk(disk: Path) -> Path:
    """Write a filler file until `disk` is full; returns it, so a test can free the space again."""
    filler = disk / "filler"
    with contextlib.suppress(OSError), open(filler, "wb") as f:
        while True:
            f.write(b"\0" * 65536)
            f.flush()
    return filler
