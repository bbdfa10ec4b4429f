"""`srs up`: a Zenoh router inside this process, then every service as its own OS process, supervised.

A crashed service is restarted with exponential back-off (the restart is logged); stop() sends SIGTERM
to every child, then SIGKILL to any still alive after a grace period. Children run in sessions of their
own, so a terminal's Ctrl-C reaches only the launcher, which stops them in order and is never left
restarting services that a stray signal stopped. Children also get SIGTERM from
the kernel if the launcher itself dies (PR_SET_PDEATHSIG), so nothing is left orphaned.
"""

from __future__ import annotations

import functools
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import zenoh

from shared.keys import instance_alive_key
from shared.launcher.deployment import Instance, instances
from shared.launcher.logbounds import MAX_LOG_BYTES, rotate_if_big
from shared.launcher.registry import ENV_PARENT_PID, ServiceSpec
from shared.liveliness import alive_instances, alive_services
from shared.messages.backbone import SchemaReply, SchemaRequest
from shared.messages.launcher import LauncherStatus, ProcessStatus, StatusRequest
from shared.orphans import die_with_parent
from shared.rpc import Server
from shared.secure.profile import ENV_IDENTITY
from shared.service import schema_of
from shared.zenoh_cli import ZenohOptions

log = logging.getLogger("srs.launcher")
BACKOFF_START_S = 0.5
BACKOFF_MAX_S = 10.0
STABLE_AFTER_S = 30.0
STOP_GRACE_S = 5.0


def service_command(name: str, endpoint: str, registry: Path | None = None, data_root: Path | None = None,
                    zenoh_config: Path | None = None, instance: str | None = None, robot: str | None = None,
                    robots: tuple[str, ...] = ()) -> list[str]:
    """The command line that runs one service (one instance of it, for one robot or for several in one process);
    the compose file runs the same one."""
    cmd = ["srs", "serve", name, *ZenohOptions(connect=endpoint, config_file=zenoh_config).connect_args()]
    if instance is not None:
        cmd += ["--instance", instance]
    if robot is not None:
        cmd += ["--robot", robot]
    if robots:
        cmd += ["--robots", ",".join(robots)]
    if registry is not None:
        cmd += ["--registry", str(registry)]
    if data_root is not None:
        cmd += ["--data-root", str(data_root)]
    return cmd


@dataclass
class Child:
    """A supervised process and its restart bookkeeping."""

    spec: ServiceSpec
    command: list[str]
    instance: Instance
    proc: subprocess.Popen | None = None
    started: float = 0.0
    restarts: int = 0
    failures: int = 0
    next_start: float = 0.0
    last_exit: int | None = None
    extra: dict = field(default_factory=dict)


class Supervisor:
    """Runs the router and supervises the service processes."""

    def __init__(self, specs: list[ServiceSpec], network: ZenohOptions, data_root: Path, registry: Path | None = None,
                 extra_options: dict[str, dict[str, str]] | None = None, replicas: dict[str, int] | None = None,
                 robot: str | None = None, robots: tuple[str, ...] = ()) -> None:
        self.network = network
        self.endpoint = network.listen
        self.data_root = data_root
        self.log_dir = data_root / "logs"
        self.children = []
        for inst in instances(specs, replicas, robot, robots):
            s = inst.spec
            cmd = service_command(s.name, network.listen, registry, data_root, network.config_file, inst.instance,
                                  inst.robot if s.host == "robot" else None, inst.robots)
            for k, v in (extra_options or {}).get(s.name, {}).items():
                cmd += ["--option", f"{k}={v}"]
            self.children.append(Child(s, cmd, inst))
        self.session: zenoh.Session | None = None
        self._server: Server | None = None
        self._token: zenoh.LivelinessToken | None = None
        self._stopping = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._watch, name="supervisor", daemon=True)
        self.max_log_bytes = MAX_LOG_BYTES

    def start(self) -> None:
        """Open the router, serve the status method, start every child and watch them."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.session = self.network.open_router()
        # one launcher per host: each answers as an instance of its own, so `srs status` asks them all
        instance = f"{socket.gethostname()}-{os.getpid()}"
        server = self._server = Server(self.session, "launcher", workers=1, instance=instance)
        server.add("status", StatusRequest, LauncherStatus, lambda _: self.status(), idempotent=True)
        server.add("_schema", SchemaRequest, SchemaReply, lambda r: schema_of("launcher", server, {}, r),
                   idempotent=True)  # as every service: what its methods take and answer
        self._token = self.session.liveliness().declare_token(instance_alive_key("launcher", instance))
        with self._lock:
            for child in self.children:
                self._spawn(child)
        self._thread.start()

    def _log_of(self, child: Child) -> Path:
        return self.log_dir / f"{child.instance.label.replace('/', '-')}.log"

    def _spawn(self, child: Child) -> None:
        rotate_if_big(self._log_of(child), self.max_log_bytes)
        out = open(self._log_of(child), "ab")  # noqa: SIM115 - the child inherits it; closed below
        argv = [sys.executable, "-m", "shared.cli", *child.command[1:]]
        child.proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                      preexec_fn=functools.partial(die_with_parent, os.getpid(), signal.SIGTERM),
                                      start_new_session=True,
                                      env={**os.environ, "PYTHONUNBUFFERED": "1", ENV_IDENTITY: child.spec.name,
                                           ENV_PARENT_PID: str(os.getpid())})
        out.close()
        child.started = time.monotonic()
        log.info("started %s (pid %d)", child.instance.label, child.proc.pid)

    def _watch(self) -> None:
        ticks = 0
        while not self._stopping.wait(0.2):
            now = time.monotonic()
            ticks += 1
            with self._lock:
                for child in self.children:
                    if ticks % 5 == 0:  # once a second
                        rotate_if_big(self._log_of(child), self.max_log_bytes)
                    if child.proc is not None and (code := child.proc.poll()) is not None:
                        lived = now - child.started
                        child.failures = 0 if lived > STABLE_AFTER_S else child.failures + 1
                        delay = min(BACKOFF_MAX_S, BACKOFF_START_S * 2 ** max(0, child.failures - 1))
                        child.last_exit, child.proc, child.next_start = code, None, now + delay
                        log.warning("%s exited with %s after %.1f s; restarting in %.1f s",
                                    child.instance.label, code, lived, delay)
                    elif child.proc is None and now >= child.next_start and not self._stopping.is_set():
                        child.restarts += 1
                        self._spawn(child)
                        log.warning("restarted %s (restart %d)", child.instance.label, child.restarts)

    def wait_ready(self, timeout: float) -> list[str]:
        """Wait until every instance's liveliness token is seen; return the labels of those still missing."""
        assert self.session is not None
        wanted = {(name, c.instance.instance): c.instance.label for c in self.children for name in c.instance.services}
        deadline = time.monotonic() + timeout
        while True:
            missing = set(wanted) - alive_instances(self.session)
            if not missing or time.monotonic() >= deadline:
                return sorted(wanted[m] for m in missing)
            time.sleep(0.1)

    def running(self) -> list[subprocess.Popen]:
        """The child processes running now (what a test or benchmark kills to see the system cope)."""
        with self._lock:
            return [c.proc for c in self.children if c.proc is not None and c.proc.poll() is None]

    def alive(self) -> set[str]:
        """Names whose liveliness tokens are declared now."""
        assert self.session is not None
        return alive_services(self.session)

    def status(self) -> LauncherStatus:
        now = time.monotonic()
        with self._lock:
            procs = [ProcessStatus(name=c.instance.label, pid=c.proc.pid if c.proc else None,
                                   state="stopped" if self._stopping.is_set() and c.proc is None else
                                   ("running" if c.proc else "backoff"),
                                   uptime_s=now - c.started if c.proc else 0.0, restarts=c.restarts, last_exit=c.last_exit,
                                   serves=c.instance.services if c.instance.robots else [])
                     for c in self.children]
        return LauncherStatus(self.endpoint, os.getpid(), procs)

    def stop(self) -> None:
        """SIGTERM every child, SIGKILL what outlives the grace period, then close the router."""
        self._stopping.set()
        if self._thread.is_alive():
            self._thread.join()
        with self._lock:
            procs = [c.proc for c in self.children if c.proc is not None]
            for p in procs:
                if p.poll() is None:
                    p.send_signal(signal.SIGTERM)
            deadline = time.monotonic() + STOP_GRACE_S
            for p in procs:
                try:
                    p.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    log.warning("pid %d ignored SIGTERM; killing it", p.pid)
                    p.kill()
                    p.wait()
            for c in self.children:
                c.proc = None
        if self._token is not None:
            self._token.undeclare()
        if self._server is not None:
            self._server.close()
        if self.session is not None:
            self.session.close()
