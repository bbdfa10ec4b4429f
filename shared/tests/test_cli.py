"""The `srs` command: every service's commands mounted, help that loads nothing heavy."""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ["numpy", "zenoh", "pybullet", "pyoxigraph", "shapely", "matplotlib", "mcap"]


def test_help_imports_nothing_heavy():
    code = f"import sys, shared.cli; print([m for m in {HEAVY!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().replace("'", '"')) == []


def test_backbone_commands_and_benches_are_mounted():
    from shared.cli import bench, main

    assert {"up", "serve", "status", "log", "router", "compose", "bench"} <= set(main.commands)
    assert {"rpc", "record"} <= set(bench.commands)


def test_status_without_a_router_says_nothing_is_alive():
    out = subprocess.run([sys.executable, "-m", "shared.cli", "status", "--connect", "tcp/127.0.0.1:1", "--json"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "no Zenoh router at tcp/127.0.0.1:1" in out.stderr
