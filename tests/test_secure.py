"""The secure profile with real processes: `srs up --secure DIR` (TLS with mutual authentication, access
control from shared/secure/policy.toml) against the attacks of issue 13, each kept as a test."""

from __future__ import annotations

import contextlib
import json
import os
import queue
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import msgspec
import pytest
import zenoh

from shared.errors import NoRouter
from shared.keys import WORLD_TOPIC, topic_key
from shared.liveliness import alive_services
from shared.messages import kb
from shared.messages.backbone import Health, HealthRequest
from shared.messages.sim import ResetReply, ResetRequest, SimState
from shared.recording.logfile import summarise
from shared.rpc import Client, NoService
from shared.secure import credentials, policy
from shared.secure.profile import ENV_DIR, ENV_IDENTITY
from shared.testing import free_port, stop_process
from shared.zconfig import open_client

pytestmark = pytest.mark.slow
SERVICES = {"recorder", "kb", "planner", "grounding-grasp", "grounding-scan", "sim", "coordinator"}


@contextlib.contextmanager
def as_identity(secure: Path | None, name: str | None) -> Iterator[None]:
    """Open sessions in this block with `name`'s certificate (or none: secure None)."""
    saved = {k: os.environ.get(k) for k in (ENV_DIR, ENV_IDENTITY)}
    os.environ.pop(ENV_DIR, None)
    os.environ.pop(ENV_IDENTITY, None)
    if secure is not None:
        os.environ[ENV_DIR] = str(secure)
    if name is not None:
        os.environ[ENV_IDENTITY] = name
    try:
        yield
    finally:
        for k, v in saved.items():
            os.environ.pop(k, None)
            if v is not None:
                os.environ[k] = v


def session_of(system: dict, name: str) -> zenoh.Session:
    with as_identity(system["secure"], name):
        return open_client(system["endpoint"], 5000)


def client(session: zenoh.Session, system: dict, name: str) -> Client:
    """A Client made as the secure process `name` makes it (it reads the profile when built)."""
    with as_identity(system["secure"], name):
        return Client(session, name)


@pytest.fixture(scope="module")
def system(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict]:
    """`srs secure init` then `srs up --secure` on a free loopback port, every service alive."""
    root = tmp_path_factory.mktemp("secure")
    secure = root / "creds"
    subprocess.run([sys.executable, "-m", "shared.cli", "secure", "init", str(secure)], check=True, capture_output=True)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    log = root / "run.mcap"
    env = {k: v for k, v in os.environ.items() if k not in (ENV_DIR, ENV_IDENTITY)}
    proc = subprocess.Popen([sys.executable, "-m", "shared.cli", "up", "--secure", str(secure), "--listen", endpoint,
                             "--data-root", str(root / "var"), "--log", str(log)],
                            start_new_session=True, stdin=subprocess.DEVNULL, env=env)
    system = {"secure": secure, "endpoint": endpoint, "log": log, "proc": proc}
    s = session_of(system, "operator")
    try:
        deadline = time.monotonic() + 120
        while SERVICES - alive_services(s):
            assert proc.poll() is None and time.monotonic() < deadline, f"not up: {SERVICES - alive_services(s)}"
            time.sleep(0.2)
    finally:
        s.close()
    yield system
    stop_process(proc, timeout=30)


def test_every_credential_file_is_0600(system: dict) -> None:
    files = list(system["secure"].iterdir())
    assert {f.name for f in files} >= {"ca.pem", "ca.key", "kb.pem", "kb.key", "operator.pem", "viewer.key"}
    assert all(f.stat().st_mode & 0o777 == 0o600 for f in files)


def test_a_client_without_a_certificate_cannot_connect(system: dict) -> None:
    tls = system["endpoint"].replace("tcp/", "tls/")
    cfg = zenoh.Config()
    cfg.insert_json5("mode", '"client"')
    cfg.insert_json5("connect/endpoints", json.dumps([tls]))
    cfg.insert_json5("connect/timeout_ms", "2000")
    cfg.insert_json5("connect/exit_on_failure", "true")
    tls_cfg = {"root_ca_certificate": str(system["secure"] / "ca.pem")}
    cfg.insert_json5("transport/link/tls", json.dumps(tls_cfg))
    with pytest.raises(zenoh.ZError):
        zenoh.open(cfg)
    # the control: the same settings plus the operator's certificate do connect
    creds = system["secure"]
    cfg.insert_json5("transport/link/tls", json.dumps(tls_cfg | {"enable_mtls": True, "connect_certificate": str(creds / "operator.pem"),
                                                                "connect_private_key": str(creds / "operator.key")}))
    zenoh.open(cfg).close()
    with as_identity(None, None), pytest.raises(NoRouter):  # plain TCP, as the attacker of the issue
        open_client(system["endpoint"], 2000)


def test_the_operator_calls_and_gets_answers(system: dict) -> None:
    s = session_of(system, "operator")
    try:
        assert client(s, system, "operator").call("kb", "location_of", kb.LocationRequest("MilkBox0"), kb.ObjectInfo).parent
        assert client(s, system, "operator").call("recorder", "_health", HealthRequest(), Health).service == "recorder"
    finally:
        s.close()


@pytest.mark.parametrize("who", ["viewer", "planner", "grounding-grasp"])
def test_a_wrong_role_gets_no_answer_from_kb_reset(system: dict, who: str) -> None:
    """The router drops the query: the caller sees NoService ("no service answers ..."), and the KB is unchanged."""
    s = session_of(system, who)
    try:
        with pytest.raises(NoService):
            client(s, system, who).call("kb", "reset", kb.Reset("milan-home"), kb.ResetReply, timeout=3)
    finally:
        s.close()
    op = session_of(system, "operator")
    try:
        assert client(op, system, "operator").call("kb", "spatial_info_of", kb.SpatialInfoRequest(None), kb.SpatialInfoReply).map != "milan-home"
    finally:
        op.close()


def test_a_fake_kb_queryable_never_answers(system: dict) -> None:
    fake = session_of(system, "planner")
    op = session_of(system, "operator")
    try:
        real = client(op, system, "operator").call("kb", "location_of", kb.LocationRequest("MilkBox0"), kb.ObjectInfo)
        forged = msgspec.json.encode(msgspec.structs.replace(real, parent="FAKE"))
        fake.declare_queryable("srs/v1/kb/location_of", lambda q: q.reply("srs/v1/kb/location_of", forged), complete=True)
        fake.liveliness().declare_token("@srs/v1/alive/kb")
        time.sleep(0.5)
        for _ in range(30):
            assert client(op, system, "operator").call("kb", "location_of", kb.LocationRequest("MilkBox0"), kb.ObjectInfo).parent != "FAKE"
        tokens = [r.ok.key_expr for r in op.liveliness().get("@srs/v1/alive/kb", timeout=2) if r.ok]
        assert len(tokens) == 1
    finally:
        fake.close()
        op.close()


def heard_by(system: dict, who: str, key: str, act: Callable[[Client], object], settle_s: float) -> list[bytes]:
    """What `who` receives on `key` while the operator does `act` with its client, and for `settle_s` after."""
    heard: queue.Queue[bytes] = queue.Queue()
    s = session_of(system, who)
    op = session_of(system, "operator")
    try:
        s.declare_subscriber(key, lambda sample: heard.put(sample.payload.to_bytes()))
        time.sleep(0.5)
        act(client(op, system, "operator"))
        time.sleep(settle_s)
        return [heard.get() for _ in range(heard.qsize())]
    finally:
        s.close()
        op.close()


@pytest.mark.parametrize("who", ["operator", "viewer", "kb"])
def test_only_the_recorder_hears_records(system: dict, who: str) -> None:
    def locate_five_times(op: Client) -> None:  # the KB records what it serves; the operator's own records go out too
        for _ in range(5):
            op.call("kb", "location_of", kb.LocationRequest("MilkBox0"), kb.ObjectInfo)

    assert heard_by(system, who, "srs-rec/v1/**", locate_five_times, 1.0) == []


@pytest.mark.parametrize("who", ["coordinator", "grounding-grasp", "grounding-scan"])
def test_the_services_that_follow_the_sim_clock_hear_its_world_stream(system: dict, who: str) -> None:
    heard = heard_by(system, who, topic_key("sim", WORLD_TOPIC),  # every sim call publishes the world
                     lambda op: op.call("sim", "reset", ResetRequest("exp2"), ResetReply), 1.0)
    assert heard and msgspec.json.decode(heard[-1], type=SimState).clock_ns > 0


def test_forged_events_and_records_are_refused(system: dict) -> None:
    heard: queue.Queue[bytes] = queue.Queue()
    op = session_of(system, "operator")
    attacker = session_of(system, "planner")
    try:
        op.declare_subscriber("srs/v1/coordinator/events", lambda sample: heard.put(sample.payload.to_bytes()))
        time.sleep(0.5)
        attacker.put("srs/v1/coordinator/events", b'{"task_id":"x","state":"succeeded"}')
        now = time.time_ns()
        attacker.put("srs-rec/v1/coordinator", json.dumps({
            "id": "forged", "caller": "coordinator", "callee": "kb", "method": "reset", "key": "srs/v1/kb/reset",
            "request_ns": now, "reply_ns": now, "latency_ms": 0.0, "outcome": "ok", "request": {"map": "FORGED-BY-ATTACKER"},
            "process": "coordinator", "seq": 1}).encode())
        time.sleep(1.0)
        assert heard.empty()
    finally:
        attacker.close()
        op.close()


def test_expired_or_open_credentials_are_a_clear_error_at_start(system: dict, tmp_path: Path) -> None:
    creds = tmp_path / "c"
    credentials.init(creds, ["router", "operator"], days=1)
    env = {**{k: v for k, v in os.environ.items() if k not in (ENV_DIR, ENV_IDENTITY)}}
    (creds / "operator.key").chmod(0o644)
    r = subprocess.run([sys.executable, "-m", "shared.cli", "--secure", str(creds), "status", "--connect", system["endpoint"]],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode != 0 and "readable by others" in r.stderr and "Traceback" not in r.stderr
    (creds / "operator.key").unlink()
    r = subprocess.run([sys.executable, "-m", "shared.cli", "--secure", str(creds), "status", "--connect", system["endpoint"]],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode != 0 and "is missing" in r.stderr and "Traceback" not in r.stderr


def test_the_operator_sees_the_status_table_over_tls(system: dict) -> None:
    env = {k: v for k, v in os.environ.items() if k not in (ENV_DIR, ENV_IDENTITY)}
    r = subprocess.run([sys.executable, "-m", "shared.cli", "--secure", str(system["secure"]), "status", "--json",
                        "--connect", system["endpoint"]], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr[-2000:]
    report = json.loads(r.stdout)
    assert set(report["alive"]) >= SERVICES and report["launcher"] is not None
    assert all("error" not in h for h in report["health"].values()), report["health"]


def test_the_fetch_task_and_its_recording_work_end_to_end(system: dict) -> None:
    env = {k: v for k, v in os.environ.items() if k not in (ENV_DIR, ENV_IDENTITY)}
    r = subprocess.run([sys.executable, "-m", "shared.cli", "--secure", str(system["secure"]), "fetch", "MilkBox0",
                        "--env", "ipa-kitchen", "--scenario", "exp2", "--connect", system["endpoint"]],
                       capture_output=True, text=True, env=env, timeout=240)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    op = session_of(system, "operator")
    try:
        extra = client(op, system, "operator").call("recorder", "_health", HealthRequest(), Health).extra
    finally:
        op.close()
    assert extra["written"] > 20 and extra["refused"] == 0


def test_the_log_names_the_policy(system: dict) -> None:
    stop_process(system["proc"], timeout=30)
    meta = summarise(system["log"])["metadata"]
    assert meta["security"]["policy_sha256"] == policy.digest()
    topics = {c["topic"] for c in summarise(system["log"])["channels"]}
    assert "srs/v1/coordinator/start" in topics and "srs/v1/kb/reset" in topics  # the CLI records nothing: the callee did
