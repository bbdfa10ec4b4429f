"""A child whose parent is killed (SIGKILL, for real) is gone soon after, both ways shared.orphans offers, and a
child whose parent was already gone when it looked leaves at once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import psutil
import pytest

# A parent (pid printed) that starts a child which sleeps for a minute unless its way out works.
_PARENT = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", %r])
print(child.pid, flush=True)
time.sleep(60)
"""
_CHILDREN = {
    "die_with_parent": "import os, time; from shared.orphans import die_with_parent; die_with_parent(os.getppid()); time.sleep(60)",
    "watch_parent": "import os, time; from shared.orphans import watch_parent; watch_parent(os.getppid()); time.sleep(60)",
}


@pytest.mark.parametrize("way", sorted(_CHILDREN))
def test_a_child_leaves_with_its_killed_parent(way: str) -> None:
    parent = subprocess.Popen([sys.executable, "-c", _PARENT % _CHILDREN[way]], stdout=subprocess.PIPE, text=True)
    child = None
    try:
        assert parent.stdout is not None
        child = psutil.Process(int(parent.stdout.readline()))
        time.sleep(1.0)  # the child is past its set-up, sleeping
        assert child.is_running() and child.status() != psutil.STATUS_ZOMBIE
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(10)
        _, alive = psutil.wait_procs([child], timeout=5.0)
        assert not alive, way
    finally:
        parent.kill()
        parent.wait()
        if child is not None and child.is_running():
            child.kill()


def test_a_child_whose_parent_is_already_gone_leaves_at_once() -> None:
    started = subprocess.run([sys.executable, "-c", "import time; from shared.orphans import die_with_parent; "
                              "die_with_parent(1); time.sleep(60)"], timeout=30)  # 1 is never its parent here
    assert started.returncode == 1
