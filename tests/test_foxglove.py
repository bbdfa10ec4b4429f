"""Foxglove shows the fetch (docs: issue 12): every schema the running system declares passes the rules of Foxglove's
JSON Schema parser, and every message of the log of a fetch is valid against its channel's schema."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import zenoh
from jsonschema import Draft202012Validator
from rich.console import Console

from harness.experiments.mission import ExperimentRun, run_experiment
from harness.experiments.thesis import EXPERIMENTS
from shared.launcher.registry import DEFAULT_REGISTRY, load_registry
from shared.messages.backbone import Health, HealthRequest, SchemaReply, SchemaRequest
from shared.recording.check import ChannelCheck, check_log
from shared.recording.logfile import recover
from shared.recording.schema_rules import problems
from shared.replay.log_reader import read
from shared.rpc import Client
from shared.testing import free_port, stop_process
from shared.viz.picture import draw, scene_at
from tests.conftest import FullSet


@pytest.fixture(scope="module")
def fetched(full_set: FullSet, session: zenoh.Session) -> ExperimentRun:
    """Experiment 2 (what `make demo` runs) on the module's set, both approaches."""
    run = run_experiment(session, EXPERIMENTS[2], Console(file=io.StringIO(), width=200))
    assert run.on_tray
    return run


def settled_log(session: zenoh.Session, quiet_s: float = 1.5) -> None:
    """Wait until the recorder has written everything and closed its chunk (its count stays still for `quiet_s`)."""
    client, last, since = Client(session, "test"), -1, time.monotonic()
    while time.monotonic() - since < quiet_s:
        written = client.call("recorder", "_health", HealthRequest(), Health).extra["written"]
        if written != last:
            last, since = written, time.monotonic()
        time.sleep(0.1)


@pytest.fixture(scope="module")
def log_copy(fetched: ExperimentRun, full_set: FullSet, session: zenoh.Session, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The set's log so far, copied whole (the recorder is still writing it)."""
    settled_log(session)
    copy = tmp_path_factory.mktemp("foxglove") / "log.mcap"
    recover(full_set.log, copy)
    return copy


@pytest.fixture(scope="module")
def log_checks(log_copy: Path) -> list[ChannelCheck]:
    """`srs log check` of the log."""
    return check_log(log_copy)


def declared_schemas(session: zenoh.Session) -> Iterator[tuple[str, dict[str, Any] | None]]:
    """Every schema every service declares: each method's request and reply, each topic's message."""
    client = Client(session, "test")
    for spec in load_registry(DEFAULT_REGISTRY):
        health = client.call(spec.name, "_health", HealthRequest(), Health)
        for method in health.methods:
            got = client.call(spec.name, "_schema", SchemaRequest(method=method), SchemaReply)
            yield f"{spec.name}/{method} request", got.request
            yield f"{spec.name}/{method} reply", got.reply
        for topic in health.topics:
            yield f"{spec.name}/{topic}", client.call(spec.name, "_schema", SchemaRequest(topic=topic), SchemaReply).message


def test_every_schema_the_running_system_declares_parses_in_foxglove(fetched: ExperimentRun, session: zenoh.Session) -> None:
    schemas = dict(declared_schemas(session))
    assert {"sim/world", "coordinator/events", "kb/events"} <= set(schemas)
    assert len(schemas) > 60
    rejected = {where: problems(schema) if schema else ["no schema"] for where, schema in schemas.items()
                if schema is None or problems(schema)}
    assert rejected == {}


def test_every_channel_of_the_log_is_accepted_and_every_message_valid(log_checks: list[ChannelCheck]) -> None:
    assert [(c.topic, c.problems, c.errors) for c in log_checks if not c.ok] == []
    topics = {c.topic for c in log_checks}
    assert {"srs/v1/sim/navigate", "srs/v1/grounding-grasp/ground", "srs/v1/coordinator/events"} <= topics
    assert {"srs/v1/sim/state", "srs/v1/sim/world"} <= topics  # the method's exchanges and the stream: apart, unmixed
    assert sum(c.messages for c in log_checks) > 200


SCENE = {"srs/v1/sim/viz/tf": "foxglove.FrameTransforms", "srs/v1/sim/viz/pose": "foxglove.PoseInFrame",
         "srs/v1/sim/viz/home": "foxglove.SceneUpdate", "srs/v1/sim/viz/robot": "foxglove.SceneUpdate",
         "srs/v1/sim/viz/things": "foxglove.SceneUpdate", "srs/v1/sim/viz/path": "foxglove.PosesInFrame",
         "srs/v1/sim/viz/trajectory": "foxglove.PosesInFrame", "srs/v1/grounding-grasp/viz/grounding": "foxglove.SceneUpdate",
         "srs/v1/grounding-scan/viz/scan": "foxglove.SceneUpdate", "srs/v1/coordinator/viz/log": "foxglove.Log"}


def test_the_scene_channels_have_foxglove_schemas(log_checks: list[ChannelCheck]) -> None:
    assert {c.topic: c.schema for c in log_checks if c.topic in SCENE} == SCENE
    assert all(c.messages > 0 for c in log_checks if c.topic in SCENE)


def test_the_simulator_channels_follow_simulated_time(fetched: ExperimentRun, log_copy: Path) -> None:
    times: dict[str, list[int]] = {}
    driving = 0.0
    for m in read(log_copy):
        times.setdefault(m.topic, []).append(m.log_time)
        if m.topic == "srs/v1/sim/navigate" and m.exchange()["outcome"] == "ok":
            driving += m.exchange()["reply"]["duration_s"]
    simulated = fetched.region.result.sim_time_s + fetched.pose.result.sim_time_s
    tf = times["srs/v1/sim/viz/tf"]
    assert (max(tf) - min(tf)) / 1e9 >= 0.95 * simulated  # the timeline is the sim's, whatever the wall clock did
    assert len(times["srs/v1/sim/viz/pose"]) >= 9 * driving  # the base pose at 10 Hz of sim time while it moves
    log = times["srs/v1/coordinator/viz/log"]
    assert (max(log) - min(log)) / 1e9 >= 0.8 * simulated  # the task's log lines on the same timeline


def test_the_picture_draws_the_scene_foxglove_shows(log_copy: Path, tmp_path: Path) -> None:
    scene = scene_at(log_copy)
    ids = {eid for _, eid in scene.entities}
    assert {"Table0", "wall0", "p_star", "region", "frs/plateau", "scan_poses"} <= ids and scene.base is not None
    out = tmp_path / "scene.png"
    draw(scene, out, "test")
    assert out.read_bytes().startswith(b"\x89PNG")


def foxglove_messages(port: int, topic: str, want: int, during: Callable[[], object], timeout: float = 120.0) -> list[dict[str, Any]]:
    """Connect with a plain WebSocket client speaking Foxglove's protocol, subscribe to `topic` once it is
    advertised, run `during` meanwhile (in a thread), and return the first `want` messages on it, each checked
    against the schema the channel advertised."""
    from websockets.sync.client import connect

    got: list[dict[str, Any]] = []
    worker = threading.Thread(target=during, daemon=True)
    deadline = time.monotonic() + timeout
    while True:
        try:
            ws = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"], open_timeout=5)  # type: ignore[list-item]
            break
        except OSError:
            assert time.monotonic() < deadline, "srs view never listened"
            time.sleep(0.2)
    with ws:
        validator = None
        worker.start()
        while len(got) < want and time.monotonic() < deadline:
            try:
                frame = ws.recv(timeout=1.0)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                msg = json.loads(frame)
                for ch in msg.get("channels", []) if msg["op"] == "advertise" else []:
                    if ch["topic"] == topic and validator is None:
                        assert ch["schemaEncoding"] == "jsonschema" and ch["schemaName"] == "foxglove.SceneUpdate"
                        validator = Draft202012Validator(json.loads(ch["schema"]))
                        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": ch["id"]}]}))
            elif frame[0] == 1 and int.from_bytes(frame[1:5], "little") == 1:  # message data of our subscription
                assert validator is not None
                body = json.loads(frame[13:])
                validator.validate(body)
                got.append(body)
    worker.join(timeout)
    return got


def test_srs_view_streams_scene_updates_of_a_fetch_to_a_websocket_client(full_set: FullSet, session: zenoh.Session) -> None:
    port = free_port()
    view = subprocess.Popen([sys.executable, "-m", "shared.cli", "view", "--connect", full_set.endpoint, "--port", str(port)],
                            start_new_session=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        fetch = lambda: run_experiment(session, EXPERIMENTS[2], Console(file=io.StringIO(), width=200))
        updates = foxglove_messages(port, "srs/v1/sim/viz/things", 5, fetch)
    finally:
        stop_process(view)
    assert len(updates) == 5
    assert all(e["frame_id"] == "map" for u in updates for e in u["entities"])
    assert any(e["id"] == "MilkBox0" for u in updates for e in u["entities"])


def test_srs_replay_plays_a_log_to_a_websocket_client(log_copy: Path, tmp_path: Path) -> None:
    port = free_port()
    out = tmp_path / "replay.out"
    with open(out, "wb") as sink:
        replay = subprocess.Popen([sys.executable, "-m", "shared.cli", "replay", str(log_copy), "--foxglove", "--rate", "20", "--port", str(port)],
                                  start_new_session=True, stdin=subprocess.DEVNULL, stdout=sink, stderr=subprocess.STDOUT)
    try:
        time.sleep(4.0)  # a viewer that comes late: the replay waits for its subscription before it plays
        assert "once a client subscribes" in out.read_text() and "played" not in out.read_text(), out.read_text()
        updates = foxglove_messages(port, "srs/v1/sim/viz/things", 3, lambda: None)
    finally:
        stop_process(replay)
    assert len(updates) == 3


def test_log_check_reports_a_channel_foxglove_would_reject(tmp_path: Path) -> None:
    from mcap.writer import Writer

    path = tmp_path / "bad.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("bad", "jsonschema", b'{"type": "object", "properties": {"x": {"anyOf": [{"type": "number"}, {"type": "null"}]}}}')
        w.add_message(w.register_channel("t", "json", sid), log_time=1, data=b'{"x": "a"}', publish_time=1)
        w.finish()
    (check,) = check_log(path)
    assert not check.ok and check.invalid == 1 and any("x" in p for p in check.problems)
