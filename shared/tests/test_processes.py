"""Services as OS processes: liveliness after kill -9, the launcher's restarts and clean shutdown."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time

import psutil

from shared.rpc import RpcError
from shared.testing import free_port, rpc_client, spawn_service, stop_process, wait_alive
from shared.tests.conftest import ECHO_REGISTRY
from shared.tests.echo_service import Echo, Sleep


def test_liveliness_token_gone_after_kill_9(router, tmp_path):
    proc = spawn_service("echo", router, registry=ECHO_REGISTRY, data_root=tmp_path)
    try:
        wait_alive(router, "echo", 20)
        os.kill(proc.pid, signal.SIGKILL)
        wait_alive(router, "echo", 20, present=False)
    finally:
        stop_process(proc)


def _status(endpoint: str) -> dict:
    out = subprocess.run([sys.executable, "-m", "shared.cli", "status", "--connect", endpoint, "--json"],
                         capture_output=True, text=True, timeout=30)
    if "no Zenoh router" in out.stderr:  # the launcher's router is not listening yet
        return {"alive": []}
    return json.loads(out.stdout)


def _wait(pred, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if (got := pred()):
            return got
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def test_launcher_restarts_a_killed_service_and_ctrl_c_leaves_nothing(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = subprocess.Popen([sys.executable, "-m", "shared.cli", "up", "--listen", endpoint, "--registry", str(ECHO_REGISTRY),
                           "--data-root", str(tmp_path)], stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        status = _wait(lambda: (s := _status(endpoint)) and set(s["alive"]) >= {"echo", "echo2", "recorder"} and s, 60, "all alive")
        procs = {p["name"]: p for p in status["launcher"]["processes"]}
        victim = procs["echo"]["pid"]
        os.kill(victim, signal.SIGKILL)

        def restarted():
            s = _status(endpoint)
            p = {x["name"]: x for x in s["launcher"]["processes"]}["echo"]
            return p["restarts"] == 1 and p["pid"] not in (None, victim) and "echo" in s["alive"] and p
        again = _wait(restarted, 60, "echo restarted")
        with rpc_client(endpoint) as c:
            assert c.call("echo", "pid", Echo(""), Echo).text == str(again["pid"])
        assert "restarted echo" in (tmp_path / "logs" / "launcher.log").read_text()
        children = [p.pid for p in psutil.Process(up.pid).children(recursive=True)]
        assert len(children) == 3
        os.killpg(up.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the whole foreground group
        assert up.wait(30) == 0
        _wait(lambda: not any(psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE for p in children),
              15, "children gone")
    finally:
        stop_process(up)


def test_sigterm_to_the_launcher_alone_stops_every_child(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = subprocess.Popen([sys.executable, "-m", "shared.cli", "up", "--listen", endpoint, "--registry", str(ECHO_REGISTRY),
                           "--data-root", str(tmp_path)], stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait(lambda: set(_status(endpoint).get("alive", ())) >= {"echo", "echo2", "recorder"}, 60, "all alive")
        children = [p.pid for p in psutil.Process(up.pid).children(recursive=True)]
        up.send_signal(signal.SIGTERM)
        assert up.wait(30) == 0
        assert not [p for p in children if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
    finally:
        stop_process(up)


def test_serve_unknown_name_is_a_usage_error():
    out = subprocess.run([sys.executable, "-m", "shared.cli", "serve", "nosuch", "--registry", str(ECHO_REGISTRY)],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "unknown service 'nosuch'" in out.stderr and "echo2" in out.stderr


def _descendants(pid: int) -> list[psutil.Process]:
    return psutil.Process(pid).children(recursive=True)


def _gone(procs: list[psutil.Process]) -> bool:
    return not [p for p in procs if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]


def test_children_of_a_killed_launcher_are_out_within_2_s_every_time(tmp_path):
    """20 times: SIGKILL the launcher (every other time just after a child was killed and is being started
    again); every process it started is gone within 2 s, and no token outlives it."""
    for attempt in range(20):
        _kill_the_launcher(tmp_path / str(attempt), mid_restart=bool(attempt % 2), attempt=attempt)


def test_a_child_busy_with_a_call_leaves_at_once_when_its_launcher_dies(tmp_path):
    """A call holds one of the echo's workers (sleep, 30 s) when the launcher is SIGKILLed: the echo neither waits for
    it nor closes toward the dead launcher's router; it is gone within 1 s (a clean close would wait for the call
    and end only by its watchdog) and its log says why."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = subprocess.Popen([sys.executable, "-m", "shared.cli", "up", "--listen", endpoint, "--registry",
                           str(ECHO_REGISTRY), "--data-root", str(tmp_path)], stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait(lambda: (s := _status(endpoint)) and "echo" in s["alive"], 60, "echo alive")
        echo = psutil.Process(next(p for p in _status(endpoint)["launcher"]["processes"] if p["name"] == "echo")["pid"])
        with rpc_client(endpoint) as client:
            def busy() -> None:
                with contextlib.suppress(RpcError):  # it cannot end well: the router goes with the launcher
                    client.call("echo", "sleep", Sleep(30), Sleep, timeout=5)
            threading.Thread(target=busy, daemon=True).start()
            time.sleep(1.0)  # the call is being served
            os.kill(up.pid, signal.SIGKILL)
            up.wait(10)
            deadline = time.monotonic() + 1.0
            while not _gone([echo]) and time.monotonic() < deadline:
                time.sleep(0.02)
            assert _gone([echo]), "the echo outlived its launcher by more than 1 s"
        assert "the launcher is gone; leaving at once" in (tmp_path / "logs" / "echo.log").read_text()
    finally:
        _kill_leftovers(up)


def _kill_leftovers(up: subprocess.Popen) -> None:
    """Whatever a killed launcher's test left running (its orphans, if the test failed), then the launcher itself."""
    for p in psutil.Process().children(recursive=True):
        if p.pid != up.pid and p.is_running():
            with contextlib.suppress(psutil.Error):
                p.kill()
    stop_process(up)


def _kill_the_launcher(root, mid_restart: bool, attempt: int) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = subprocess.Popen([sys.executable, "-m", "shared.cli", "up", "--listen", endpoint, "--registry",
                           str(ECHO_REGISTRY), "--data-root", str(root)], stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait(lambda: (s := _status(endpoint)) and set(s["alive"]) >= {"echo", "echo2", "recorder"}, 60, "all alive")
        if mid_restart:
            echo = next(p for p in _status(endpoint)["launcher"]["processes"] if p["name"] == "echo")["pid"]
            os.kill(echo, signal.SIGKILL)
            _wait(lambda: len(_descendants(up.pid)) >= 3 and echo not in [p.pid for p in _descendants(up.pid)],
                  10, "echo being restarted")
        children = _descendants(up.pid)
        os.kill(up.pid, signal.SIGKILL)
        up.wait(10)
        deadline = time.monotonic() + 2.0
        while not _gone(children) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _gone(children), f"attempt {attempt}: {[p.pid for p in children if p.is_running()]} outlived the launcher"
    finally:
        _kill_leftovers(up)
