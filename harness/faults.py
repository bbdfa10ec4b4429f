"""`srs bench faults`: one fetch per part of the system with that part killed for real (kill -9) mid-fetch, on a
system started as `srs up` starts it (the launcher its own process, the router inside it, every service its own
supervised process, a paced simulator so that a fetch lasts some seconds). Per part: how long it took to be back,
how the task ended and how long after the kill, and how many exchange records the recorder lost meanwhile. The
baseline is the same fetch with nothing killed, in the same run.

The coordinator's second row stops it cleanly (SIGTERM) instead: it must do as well as after a crash. The parts
are killed where they matter: the planner as the task plans, the groundings as it grounds, the KB as it
tells the KB where it is, the rest while the base drives. The launcher's row starts `srs up` again on the same
state directory: every process restarted at once, the coordinator takes its task up from its journal.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
import psutil
import zenoh

from shared.keys import topic_key
from shared.launcher.registry import DEFAULT_REGISTRY, load_registry
from shared.liveliness import alive_services
from shared.messages import sim
from shared.messages.backbone import Health, HealthRequest
from shared.messages.coordinator import StartReply, StartRequest, TaskEvent, TaskRequest, TaskStatus
from shared.messages.record import Exchange
from shared.recording.ledger import durable_ns, ledger_path
from shared.rpc import Client, RpcError
from shared.testing import free_port
from shared.zconfig import open_client

PARTS = ("kb", "planner", "grounding-grasp", "grounding-scan", "sim", "recorder", "coordinator", "coordinator-stop", "launcher")
CLEAN_STOPS = {"coordinator-stop": "coordinator"}
"""Rows whose process is stopped cleanly (SIGTERM, as the launcher stops or restarts it) rather than killed."""
DRIVE_DELAY_S = 0.5
"""How far into a drive the parts killed while driving are killed."""
PACE = 4.0
"""The simulator's real-time factor: a move of a few metres takes a second or two of wall time."""
SCENARIO = "exp2"
OBJECT = "MilkBox0"
READY_S = 180.0
TASK_S = 240.0
STILL_M = 1e-4
"""The base counts as stopped once it moves less than this between two looks POLL_S apart."""
POLL_S = 0.05


@dataclass
class Row:
    """What one kill did."""

    part: str
    task_id: str = ""
    restart_s: float | None = None
    outcome: str = ""
    reason: str = ""
    time_to_outcome_s: float | None = None
    records_lost: int | None = None
    resumes: int = 0
    base_stopped_s: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def registry_for(folder: Path, pace: float, scenario: str) -> Path:
    """The shipped services with the simulator paced and (re)started with `scenario` loaded, as a registry file."""
    lines = []
    for spec in load_registry(DEFAULT_REGISTRY, with_recorder=False):
        options = dict(spec.options)
        if spec.name == "sim":
            options.update(pace=str(pace), scenario=scenario)
        lines += ["[[service]]", f'name = "{spec.name}"', f'target = "{spec.target}"', f'host = "{spec.host}"',
                  f"stateless = {'true' if spec.stateless else 'false'}"]
        if options:
            lines.append("options = {" + ", ".join(f'{k} = "{v}"' for k, v in options.items()) + "}")
        lines.append("")
    path = folder / "services.toml"
    path.write_text("\n".join(lines))
    return path


class System:
    """`srs up` as its own process on a free loopback port, its state, logs and MCAP log under `root`."""

    def __init__(self, root: Path, pace: float = PACE, scenario: str = SCENARIO) -> None:
        self.root = root
        root.mkdir(parents=True, exist_ok=True)
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.registry = registry_for(root, pace, scenario)
        self.names = ["recorder", *(s.name for s in load_registry(self.registry, with_recorder=False))]
        self.up: subprocess.Popen | None = None
        self.session: zenoh.Session | None = None
        self.client: Client | None = None
        self._events: list[TaskEvent] = []
        self._heard: dict[tuple[str, int], float] = {}
        self._cond = threading.Condition()
        self._sub: Any = None

    def start(self, ready_s: float = READY_S) -> float:
        """Start `srs up` (again, on the same state) and wait until every service is alive; the seconds it took."""
        t0 = time.monotonic()
        out = open(self.root / "up.out", "ab")  # noqa: SIM115 - the child's, closed below
        self.up = subprocess.Popen([sys.executable, "-m", "shared.cli", "up", "--listen", self.endpoint, "--registry",
                                    str(self.registry), "--data-root", str(self.root), "--log", str(self.root / "run.mcap"),
                                    "--ready-timeout", str(ready_s)], stdout=out, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, start_new_session=True, env={**os.environ, "COLUMNS": "160"})
        out.close()
        self._connect(t0 + ready_s)
        self.wait_alive(self.names, t0 + ready_s)
        return time.monotonic() - t0

    def _connect(self, deadline: float) -> None:
        """A session on the launcher's router (retried while it starts), following the coordinator's events."""
        while True:
            try:
                self.session = open_client(self.endpoint, connect_timeout_ms=2000)
                break
            except Exception:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no router on {self.endpoint}") from None
                time.sleep(0.2)
        self.client = Client(self.session, "bench-faults")
        decode = msgspec.json.Decoder(TaskEvent).decode
        self._sub = self.session.declare_subscriber(topic_key("coordinator", "events"),
                                                    lambda s: self._on_event(decode(s.payload.to_bytes())))

    def _on_event(self, event: TaskEvent) -> None:
        with self._cond:
            self._events.append(event)
            self._heard.setdefault((event.task_id, event.seq), time.monotonic())
            self._cond.notify_all()

    def heard_at(self, event: TaskEvent) -> float:
        """When (monotonic) the bench first heard `event`."""
        with self._cond:
            return self._heard[(event.task_id, event.seq)]

    def wait_event(self, match: Callable[[TaskEvent], bool], timeout: float) -> TaskEvent:
        """The first coordinator event matching (TimeoutError if none comes)."""
        with self._cond:
            got = self._cond.wait_for(lambda: next((e for e in self._events if match(e)), None), timeout)
        if got is None:
            raise TimeoutError("the awaited coordinator event never came")
        return got

    def wait_alive(self, names: list[str], deadline: float) -> None:
        """Wait until every one of `names` holds its liveliness token."""
        assert self.session is not None
        while not set(names) <= alive_services(self.session):
            if time.monotonic() > deadline:
                raise TimeoutError(f"not alive: {sorted(set(names) - alive_services(self.session))}")
            time.sleep(0.05)

    def pid(self, name: str) -> int | None:
        """The pid of service `name`'s process under the launcher, if it runs."""
        assert self.up is not None
        with contextlib.suppress(psutil.Error):
            for p in psutil.Process(self.up.pid).children():
                with contextlib.suppress(psutil.Error):
                    cmd = p.cmdline()
                    if "serve" in cmd and cmd[cmd.index("serve") + 1] == name and p.status() != psutil.STATUS_ZOMBIE:
                        return p.pid
        return None

    def kill(self, name: str, sig: int = signal.SIGKILL) -> int:
        """kill -9 (or send `sig` to) service `name` (or the launcher itself, "launcher"); its pid."""
        assert self.up is not None
        pid = self.up.pid if name == "launcher" else self.pid(name)
        if pid is None:
            raise RuntimeError(f"{name} is not running")
        os.kill(pid, sig)
        return pid

    def back(self, name: str, old: int, deadline: float) -> float:
        """Wait until `name` runs again in a new process that holds its token; when (monotonic)."""
        assert self.session is not None
        while True:
            pid = self.pid(name)
            if pid not in (None, old) and name in alive_services(self.session):
                return time.monotonic()
            if time.monotonic() > deadline:
                raise TimeoutError(f"{name} did not come back")
            time.sleep(0.05)

    def call(self, service: str, method: str, request: msgspec.Struct, reply_type: type, timeout: float = 10.0) -> Any:
        """One call from the bench (not recorded)."""
        assert self.client is not None
        return self.client.call(service, method, request, reply_type, timeout)

    def recorder_losses(self) -> int:
        """What the running recorder counts as lost: gaps in the processes' records, and drops."""
        h = self.call("recorder", "_health", HealthRequest(), Health)
        return int(h.extra["gaps"]) + int(h.extra["dropped"])

    def status(self, task_id: str) -> TaskStatus | None:
        """The task's status, or None while the coordinator does not answer."""
        try:
            return self.call("coordinator", "status", TaskRequest(task_id), TaskStatus, timeout=2.0)
        except RpcError:
            return None

    def disconnect(self) -> None:
        """Drop the bench's session (the router it is on is going away)."""
        if self._sub is not None:
            with contextlib.suppress(Exception):
                self._sub.undeclare()
        if self.client is not None:
            self.client.close()
        if self.session is not None:
            with contextlib.suppress(Exception):
                self.session.close()
        self.session = self.client = self._sub = None

    def stop(self) -> None:
        """Stop `srs up` and everything under it."""
        self.disconnect()
        if self.up is not None and self.up.poll() is None:
            children = psutil.Process(self.up.pid).children(recursive=True)
            self.up.send_signal(signal.SIGTERM)
            try:
                self.up.wait(30)
            except subprocess.TimeoutExpired:
                self.up.kill()
                self.up.wait()
            for p in children:
                with contextlib.suppress(psutil.Error):
                    p.kill()


@contextlib.contextmanager
def running(root: Path) -> Iterator[System]:
    """A started system, stopped afterwards whatever happens."""
    system = System(root)
    try:
        system.start()
        yield system
    finally:
        system.stop()


def base_stopped(system: System, deadline: float) -> float | None:
    """When (monotonic) the base stands still: two looks at its true pose POLL_S apart that agree."""
    last = None
    while time.monotonic() < deadline:
        try:
            pose = system.call("sim", "state", sim.StateRequest(), sim.SimState, timeout=1.0).pose
        except RpcError:
            return None
        if last is not None and abs(pose.x - last.x) + abs(pose.y - last.y) < STILL_M:
            return time.monotonic() - POLL_S
        last = pose
        time.sleep(POLL_S)
    return None


def entering(path_end: str) -> Callable[[TaskEvent], bool]:
    """An event starting a state whose path ends with `path_end`."""
    return lambda e: e.kind == "enter" and e.path.endswith(path_end)


def called(call: str) -> Callable[[TaskEvent], bool]:
    """An event telling of a call just done (its exchange records just sent to the recorder)."""
    return lambda e: e.kind == "step" and e.step is not None and e.step.call == call


DRIVING = entering("/MOVE")
KILL_AT: dict[str, Callable[[TaskEvent], bool]] = {
    "planner": entering("/PLAN"), "grounding-scan": entering("/GROUND_SCAN_POSES"),
    "grounding-grasp": entering("/GROUND_REGION"), "kb": entering("/AT_WORKSPACE"), "recorder": called("sim.navigate")}
"""Where a part is killed: as the state that calls it starts, the recorder just after a call (its records on the
way in); the others DRIVE_DELAY_S into the first drive."""


def run_part(system: System, part: str, when: Callable[[TaskEvent], bool] | None = None, task_s: float = TASK_S,
             sig: int = signal.SIGKILL) -> Row:
    """One fetch with `part` killed mid-fetch ("none": the baseline), at the task's first event matching `when`
    (default: where KILL_AT says, else DRIVE_DELAY_S into the first drive), by `sig` (SIGTERM: a clean stop);
    what came of it."""
    before = system.recorder_losses()
    t_start, start_ns = time.monotonic(), time.time_ns()
    kill_ns = start_ns
    task_id = system.call("coordinator", "start", StartRequest(OBJECT, scenario=SCENARIO), StartReply).task_id
    row = Row(part, task_id)
    t_kill = t_start
    name, sig = (CLEAN_STOPS[part], signal.SIGTERM) if part in CLEAN_STOPS else (part, sig)
    if part != "none":
        at = when or KILL_AT.get(part, DRIVING)
        system.wait_event(lambda e: e.task_id == task_id and at(e), 60.0)
        if at is DRIVING:
            time.sleep(DRIVE_DELAY_S)
        if part == "launcher":
            before = 0  # every counter starts again with the new recorder
            t_kill, kill_ns = time.monotonic(), time.time_ns()
            system.kill("launcher", sig)
            assert system.up is not None
            system.up.wait(30)
            system.disconnect()
            row.restart_s = system.start()
        else:
            t_kill, kill_ns = time.monotonic(), time.time_ns()
            old = system.kill(name, sig)
            if part == "recorder" and (durable := durable_ns(ledger_path(system.root / "run.mcap"))):
                row.extra["durable_before_kill_s"] = (kill_ns - durable) / 1e9  # its ledger's last word: received by then, on disk
            if name == "coordinator":
                stopped = base_stopped(system, t_kill + 10.0)
                row.base_stopped_s = None if stopped is None else stopped - t_kill
            row.restart_s = system.back(name, old, t_kill + 60.0) - t_kill
            if part == "recorder":
                before = 0  # the new recorder counts from 0, the losses around its predecessor's death included
    deadline = time.monotonic() + task_s
    while True:
        status = system.status(task_id)
        if status is not None and status.result is not None:
            break
        if time.monotonic() > deadline:
            row.outcome, row.reason = "no outcome", f"the task had not ended {task_s:.0f} s after the kill"
            return row
        time.sleep(0.1)
    row.time_to_outcome_s = time.monotonic() - t_kill
    row.extra["task_s"] = time.monotonic() - t_start
    row.outcome, row.reason, row.resumes = status.result.outcome, status.result.reason, status.resumes
    end_ns = time.time_ns()
    time.sleep(1.5)  # the last records reach the disk (the recorder's pairing window, then a flush)
    row.records_lost = system.recorder_losses() - before
    if name not in ("coordinator", "launcher"):  # the coordinator numbers its records afresh when it restarts
        missing, last_kept = missing_around(coordinator_records(system.root), start_ns, end_ns)
        row.extra["coordinator_records_missing"] = missing
        bounds = [(kill_ns - last_kept) / 1e9] if last_kept is not None else []
        if "durable_before_kill_s" in row.extra:
            bounds.append(row.extra["durable_before_kill_s"])
        if missing and bounds:
            row.extra["loss_window_s"] = min(bounds)
    return row


def coordinator_records(root: Path) -> list[tuple[int, int]]:
    """(seq, reply ns: about when it was sent) of the coordinator's records in the logs under `root` (run.mcap and its continuations, each
    read as `srs log recover` reads a file cut short). The coordinator's records are never joined into another
    process's (only the bench, which records nothing, calls it), so every one sent is there unless lost."""
    from mcap.reader import make_reader

    from shared.recording.logfile import recover

    decode = msgspec.json.Decoder(Exchange).decode
    found = []
    for n, log_file in enumerate(sorted(root.glob("run*.mcap"))):
        fixed = root / "recovered" / f"{n}.mcap"
        fixed.parent.mkdir(exist_ok=True)
        try:
            recover(log_file, fixed)
        except Exception:
            continue
        with open(fixed, "rb") as f:
            for _, _, message in make_reader(f).iter_messages():  # by content: whatever the channel's schema
                try:
                    rec = decode(message.data)
                except msgspec.DecodeError:
                    continue
                if rec.process == "coordinator":
                    found.append((rec.seq, rec.reply_ns))
    return found


def missing_around(records: list[tuple[int, int]], start_ns: int, end_ns: int) -> tuple[int, int | None]:
    """Of the seqs between the first and the last record sent from `start_ns` to `end_ns` (one run of the process):
    how many are in no log, and when the kept record just before the first missing one was sent (what was lost
    was sent after it)."""
    sent = {seq: ns for seq, ns in records}
    inside = [seq for seq, ns in records if start_ns <= ns <= end_ns]
    if not inside:
        return 0, None
    gone = [seq for seq in range(min(inside), max(inside) + 1) if seq not in sent]
    if not gone:
        return 0, None
    return len(gone), max((ns for seq, ns in records if seq < gone[0]), default=None)


def bench_faults(root: Path, parts: tuple[str, ...] = PARTS, progress: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """The baseline fetch, then one fetch per part killed; the launcher's row last (it restarts everything)."""
    rows = []
    with running(root / "system") as system:
        for part in ("none", *sorted(parts, key=lambda p: p == "launcher")):
            progress(part)
            rows.append(run_part(system, part))
    base = rows[0].extra.get("task_s")
    for r in rows:
        if base and "task_s" in r.extra:
            r.extra["slower_than_baseline"] = r.extra["task_s"] / base
    target = all(r.outcome == "succeeded" for r in rows if r.part not in ("sim", "launcher"))
    sim_row = next((r for r in rows if r.part == "sim"), None)
    sim_ok = sim_row is None or sim_row.outcome == "succeeded" or bool(sim_row.reason)
    return {"rows": [msgspec.to_builtins(r) for r in rows], "baseline_s": base, "target_met": target and sim_ok,
            "records_lost_outside_recorder_kill": sum(r.records_lost or 0 for r in rows if r.part not in ("recorder", "launcher")),
            "recorder_loss_window_s": next((r.extra.get("loss_window_s") for r in rows if r.part == "recorder"), None)}


def table(figures: dict[str, Any]) -> Any:
    """The rows as a rich table."""
    from rich.table import Table

    window = figures.get("recorder_loss_window_s")
    t = Table(title=f"bench faults: baseline fetch {figures['baseline_s']:.1f} s" +
              (f"; the killed recorder lost only what was sent in its last ≤ {window:.2f} s" if window is not None else ""))
    for col in ("killed", "restart", "task", "time to outcome", "task × baseline", "records lost (counted / coordinator's missing)",
                "resumes", "reason"):
        t.add_column(col)
    for r in figures["rows"]:
        ratio = r["extra"].get("slower_than_baseline")
        stopped = f"base stopped {r['base_stopped_s']:.2f} s after the kill" if r["base_stopped_s"] is not None else ""
        t.add_row(r["part"], "—" if r["restart_s"] is None else f"{r['restart_s']:.2f} s", r["outcome"],
                  "—" if r["time_to_outcome_s"] is None else f"{r['time_to_outcome_s']:.1f} s",
                  "—" if ratio is None else f"{ratio:.2f}",
                  f"{'—' if r['records_lost'] is None else r['records_lost']} / {r['extra'].get('coordinator_records_missing', '—')}",
                  str(r["resumes"]), "; ".join(x for x in (r["reason"], stopped) if x))
    return t
