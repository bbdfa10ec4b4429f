"""Hostile input over every method of every service, the real system running on loopback (`srs up`): requests
generated from each method's published JSON Schema (hypothesis) and the classics (tests/hostile_inputs.py), at
least 10,000 a run, sent many at a time. Every reply must be a typed error other than `internal`, or decode as
the method's reply type; no request may go unanswered; afterwards every service still runs as the same process
and answers a valid caller as it did before, about as fast; and the size limits the README documents are those
`_schema` publishes."""

from __future__ import annotations

import importlib
import os
import pkgutil
import queue
import re
import statistics
import subprocess
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
import pytest
import zenoh

import shared.messages
from shared.geometry import Box, Point3D, Pose2D
from shared.keys import method_key
from shared.launcher.registry import load_registry
from shared.liveliness import wait_alive
from shared.messages.backbone import Health, HealthRequest, SchemaReply, SchemaRequest
from shared.messages.coordinator import TaskRequest, TaskStatus
from shared.messages.errors import ERROR_CODES, ErrorReply
from shared.messages.grounding import ReachReply, ReachRequest, ScanReply, ScanRequest
from shared.messages.kb import ObjectsReply, ObjectsRequest, PlacesReply, PlacesRequest, Reset, ResetReply
from shared.messages.launcher import LauncherStatus, StatusRequest
from shared.messages.planner import SolveReply, SolveRequest
from shared.messages.sim import ResetReply as SimResetReply
from shared.messages.sim import ResetRequest as SimResetRequest
from shared.recording.schema import foxglove_schema
from shared.rpc import DEFAULT_REQUEST_BYTES, Client, RemoteError
from shared.testing import free_port, stop_process
from shared.zconfig import open_client
from tests.hostile_inputs import classics, generated

REPO = Path(__file__).resolve().parents[1]
GENERATED_PER_METHOD = 190
AT_LEAST = 10_000
CALLERS_PER_SERVICE = 6
REPLY_TIMEOUT_S = 60.0
READY_S = 120.0
_error = msgspec.json.Decoder(ErrorReply)


@dataclass
class Method:
    """One served method as its service describes it."""

    service: str
    name: str
    request: dict[str, Any]
    reply_type: type
    max_bytes: int

    @property
    def key(self) -> str:
        return method_key(self.service, self.name)


@dataclass
class Verdicts:
    """What came back: counts by outcome, the failures, and the tasks a hostile `start` began."""

    outcomes: Counter[str] = field(default_factory=Counter)
    failures: list[str] = field(default_factory=list)
    tasks: list[str] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)


@pytest.fixture(scope="module")
def system(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Every service of the product's registry and the recorder, started by `srs up` on a free port."""
    root = tmp_path_factory.mktemp("hostile")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    launcher = subprocess.Popen(
        [sys.executable, "-m", "shared.cli", "up", "--listen", endpoint, "--data-root", str(root),
         "--log", str(root / "hostile.mcap"), "--ready-timeout", str(READY_S)],
        start_new_session=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        for spec in load_registry():
            wait_alive(endpoint, spec.name, READY_S)
        yield endpoint
    finally:
        stop_process(launcher)


@pytest.fixture(scope="module")
def client(system: str) -> Iterator[Client]:
    session = open_client(system)
    yield Client(session, "hostile")
    session.close()


def _message_types() -> dict[str, list[type]]:
    """Every Struct of shared.messages by name (two modules may use one name: sim's and grounding's GraspRequest)."""
    found: dict[str, list[type]] = {}
    for info in pkgutil.iter_modules(shared.messages.__path__):
        module = importlib.import_module(f"shared.messages.{info.name}")
        for value in vars(module).values():
            if isinstance(value, type) and issubclass(value, msgspec.Struct) and value not in found.get(value.__name__, []):
                found.setdefault(value.__name__, []).append(value)
    return found


def _reply_type(name: str, schema: dict[str, Any] | None, types: dict[str, list[type]]) -> type:
    """The message type the service says it replies with: the one of that name whose schema is the published one."""
    matches = [tp for tp in types.get(name, []) if foxglove_schema(tp) == schema]
    assert len(matches) == 1, f"no one message type {name} has the published reply schema ({matches})"
    return matches[0]


@pytest.fixture(scope="module")
def methods(client: Client) -> list[Method]:
    """Every method of every service, from its `_health` and `_schema`."""
    types = _message_types()
    found = []
    for spec in load_registry():
        for name in client.call(spec.name, "_health", HealthRequest(), Health).methods:
            got = client.call(spec.name, "_schema", SchemaRequest(method=name), SchemaReply)
            assert got.request is not None and got.max_bytes is not None, (spec.name, name)
            found.append(Method(spec.name, name, got.request, _reply_type(got.names[1], got.reply, types), got.max_bytes))
    got = client.call("launcher", "_schema", SchemaRequest(method="status"), SchemaReply)  # its process table too
    assert got.names == ["StatusRequest", "LauncherStatus"] and got.idempotent and got.max_bytes == DEFAULT_REQUEST_BYTES
    found.append(Method("launcher", "status", got.request, _reply_type(got.names[1], got.reply, types), got.max_bytes))
    return found


def _names(client: Client) -> list[str]:
    """Names the system knows (objects, classes, furniture, places, maps, scenarios, a profile) and some it does not."""
    objects = client.call("kb", "objects", ObjectsRequest(), ObjectsReply).objects
    places = client.call("kb", "places", PlacesRequest(), PlacesReply).places
    known = [o.name for o in objects] + [o.cls for o in objects] + [o.parent for o in objects] + [p.name for p in places]
    known += [p.stem for p in (REPO / "shared" / "environments").glob("*.json")]
    known += [p.stem for p in (REPO / "shared" / "scenarios").glob("*.json")]
    return sorted(set(known) - {""}) + ["cob3", "", "NoSuchThing", "milk", "../../etc/passwd", "é" * 300, "\x00"]


def _judge(m: Method, payload: bytes, replies: list[zenoh.Reply], verdicts: Verdicts) -> None:
    """One reply, typed error or decodable, for one request."""
    outcome, failure = "ok", None
    if not replies:
        outcome, failure = "no reply", "no reply at all"
    elif (ok := replies[0].ok) is not None:
        try:
            reply = msgspec.json.decode(ok.payload.to_bytes(), type=m.reply_type)
            if m.key == method_key("coordinator", "start"):
                with verdicts.lock:
                    verdicts.tasks.append(reply.task_id)
        except msgspec.DecodeError as exc:
            outcome, failure = "broken reply", f"a reply that is no {m.reply_type.__name__}: {exc}"
    else:
        err = replies[0].err
        assert err is not None
        raw = err.payload.to_bytes()
        try:
            error = _error.decode(raw)
            outcome = error.code
            if error.code == "internal" or error.code not in ERROR_CODES:
                failure = f"{error.code}: {error.message[:200]}"
        except msgspec.DecodeError:
            outcome, failure = "untyped error", f"an error that is no ErrorReply: {raw[:200]!r}"
    with verdicts.lock:
        verdicts.outcomes[outcome] += 1
        if failure is not None:
            verdicts.failures.append(f"{m.key} <- {payload[:160]!r}{'...' if len(payload) > 160 else ''}: {failure}")


def _flood(session: zenoh.Session, work: dict[str, list[tuple[Method, bytes]]], verdicts: Verdicts) -> dict[str, float]:
    """Send every request, CALLERS_PER_SERVICE at a time to each service, all services at once; the seconds each
    service took."""
    t0 = time.perf_counter()
    took: dict[str, float] = {}

    def caller(service: str, jobs: queue.Queue[tuple[Method, bytes]]) -> None:
        while True:
            try:
                m, payload = jobs.get_nowait()
            except queue.Empty:
                took[service] = time.perf_counter() - t0
                return
            _judge(m, payload, list(session.get(m.key, payload=payload, timeout=REPLY_TIMEOUT_S)), verdicts)

    threads = []
    for service, service_jobs in work.items():
        jobs: queue.Queue[tuple[Method, bytes]] = queue.Queue()
        for job in service_jobs:
            jobs.put(job)
        threads += [threading.Thread(target=caller, args=(service, jobs)) for _ in range(CALLERS_PER_SERVICE)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return took


TINY_DOMAIN = "(define (domain t) (:predicates (done)) (:action go :parameters () :precondition () :effect (done)))"
TINY_PROBLEM = "(define (problem t) (:domain t) (:init) (:goal (done)))"
TABLE = Box("Table", 0.0, 0.0, 0.0, 0.9, 0.9, 0.74)


def _probes(client: Client) -> dict[str, Callable[[], Any]]:
    """A valid call per service whose answer does not depend on what came before it."""
    def kb() -> Any:
        client.call("kb", "reset", Reset("ipa-kitchen"), ResetReply, timeout=30)
        return client.call("kb", "objects", ObjectsRequest(), ObjectsReply)

    def coordinator() -> Any:
        with pytest.raises(RemoteError) as err:
            client.call("coordinator", "status", TaskRequest("no-such-task"), TaskStatus)
        return err.value.code

    return {
        "recorder": lambda: client.call("recorder", "_schema", SchemaRequest(method="_health"), SchemaReply),
        "kb": kb,
        "grounding-grasp": lambda: client.call("grounding-grasp", "reach", ReachRequest(Pose2D(0.0, 0.0, 0.0),
                                                                                         Point3D(0.8, 0.0, 0.9)), ReachReply),
        "grounding-scan": lambda: client.call("grounding-scan", "ground", ScanRequest(Pose2D(2.0, 0.0, 0.0),
                                                                                       workspace="Table",
                                                                                       furniture=[TABLE]), ScanReply),
        "sim": lambda: client.call("sim", "reset", SimResetRequest(scenario="exp2"), SimResetReply, timeout=60),
        "planner": lambda: client.call("planner", "solve", SolveRequest(TINY_DOMAIN, TINY_PROBLEM), SolveReply),
        "coordinator": coordinator,
    }


def _probe_all(client: Client) -> dict[str, tuple[Any, float]]:
    """Each service's probe answer and its median latency over three calls."""
    out = {}
    for service, probe in _probes(client).items():
        times, answer = [], None
        for _ in range(3):
            t0 = time.perf_counter()
            answer = probe()
            times.append(time.perf_counter() - t0)
        out[service] = (answer, statistics.median(times))
    return out


def _pids(client: Client) -> dict[str, int]:
    """Each service's process, and the launcher's."""
    pids = {s.name: client.call(s.name, "_health", HealthRequest(), Health).pid for s in load_registry()}
    return {**pids, "launcher": client.call("launcher", "status", StatusRequest(), LauncherStatus).pid}


def test_every_method_of_every_service_survives_hostile_input(client: Client, methods: list[Method]) -> None:
    assert {m.service for m in methods} == {s.name for s in load_registry()} | {"launcher"}
    t_start = time.perf_counter()
    names = _names(client)
    work: dict[str, list[tuple[Method, bytes]]] = {}
    for i, m in enumerate(methods):
        inputs = classics(m.request, m.max_bytes, names, seed=i) + generated(m.request, names, GENERATED_PER_METHOD)
        work.setdefault(m.service, []).extend((m, p) for p in inputs)
    total = sum(len(w) for w in work.values())
    assert total >= AT_LEAST, total
    before, pids = _probe_all(client), _pids(client)
    print(f"\nmade {total} requests and probed in {time.perf_counter() - t_start:.1f} s")

    verdicts = Verdicts()
    t0 = time.perf_counter()
    took = _flood(client.session, work, verdicts)
    seconds = time.perf_counter() - t0
    print(f"\n{total} hostile requests over {len(methods)} methods in {seconds:.1f} s: {dict(verdicts.outcomes)}; "
          f"seconds per service: { {k: round(v, 1) for k, v in took.items()} }")
    assert sum(verdicts.outcomes.values()) == total
    assert not verdicts.failures, f"{len(verdicts.failures)} bad replies:\n" + "\n".join(verdicts.failures[:30])

    for task in verdicts.tasks:  # what a hostile but valid `start` began
        client.call("coordinator", "cancel", TaskRequest(task), TaskStatus, timeout=30)
    after = _probe_all(client)
    assert _pids(client) == pids, "a service was restarted"
    for service, (answer, latency) in after.items():
        assert answer == before[service][0], service
        assert latency <= 5 * before[service][1] + 0.5, (service, before[service][1], latency)


def test_the_readme_documents_each_methods_size_limit(methods: list[Method]) -> None:
    readme = (REPO / "README.md").read_text()
    rows = {m.group(1): [n.strip("` ") for n in m.group(2).split(",")]
            for m in re.finditer(r"^\| (\d+ [KM]iB) \([\d,]+ bytes\)[^|]*\| (.*) \|$", readme, re.M)}
    assert set(rows) == {"1 MiB", "64 KiB"}, rows
    large = {f"{m.service}/{m.name}" for m in methods if m.max_bytes == 1 << 20}
    assert large == set(rows["1 MiB"])
    assert all(m.max_bytes == 64 << 10 for m in methods if f"{m.service}/{m.name}" not in large)
