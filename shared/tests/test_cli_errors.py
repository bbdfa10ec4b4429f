"""Every `srs` command, run as a user runs it with nothing running or with a bad file: one line on stderr naming
the problem, a non-zero exit, never a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.writer import Writer

from shared.testing import free_port, running_router

LONG_TOPIC = "srs/v1/grounding-grasp/a-rather-long-method-name"


def _srs(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "shared.cli", *args], capture_output=True, text=True, timeout=120,
                          cwd=cwd, stdin=subprocess.DEVNULL)


def _assert_clean(out: subprocess.CompletedProcess[str], says: str, code: int = 1) -> None:
    assert out.returncode == code, (out.returncode, out.stdout, out.stderr)
    assert "Traceback" not in out.stderr + out.stdout, out.stderr
    errors = [line for line in out.stderr.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1 and says in errors[0], out.stderr


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A good log (one channel with a long topic), and the usual bad ones: empty, not MCAP, cut short."""
    d = tmp_path_factory.mktemp("files")
    with open(d / "good.mcap", "wb") as f:
        w = Writer(f)
        w.start(profile="srs", library="test")
        schema = w.register_schema("srs.test.Note", "jsonschema", b'{"type": "object"}')
        channel = w.register_channel(LONG_TOPIC, "json", schema)
        for i in range(3):
            w.add_message(channel, log_time=i * 1_000_000, data=b'{"n": 1}', publish_time=i * 1_000_000)
        w.finish()
    good = (d / "good.mcap").read_bytes()
    (d / "cut.mcap").write_bytes(good[: len(good) // 2])
    (d / "empty.mcap").write_bytes(b"")
    (d / "text.mcap").write_text("not a log at all\n")
    (d / "bad.json").write_text('{"furniture": [')
    (d / "bad.pddl").write_text("(define (domain")
    (d / "bad.json5").write_text("{mode: ")
    return d


NOBODY = f"tcp/127.0.0.1:{free_port()}"
NO_ROUTER = f"no Zenoh router at {NOBODY} (is `srs up` running?)"


@pytest.mark.parametrize("args", [
    ["status"],
    ["kb", "sparql", "ASK {{}}"],
    ["kb", "reset", "ipa-kitchen"],
    ["fetch", "MilkBox0", "--env", "ipa-kitchen"],
    ["demo", "--experiment", "2"],
    ["replay", "{good}"],
    ["replay", "{good}", "--verify"],
    ["serve", "kb", "--connect-timeout", "0"],
], ids=lambda a: " ".join(a[:2]))
def test_nothing_running_is_said_at_once(files: Path, args: list[str]) -> None:
    argv = [a.format(good=files / "good.mcap") for a in args] + ["--connect", NOBODY]
    t = time.monotonic()
    out = _srs(*argv, cwd=files)
    took = time.monotonic() - t
    _assert_clean(out, NO_ROUTER)
    assert took < 9.0, f"took {took:.1f} s: the router is not waited for"  # once it took the 10 s connect timeout


@pytest.mark.parametrize("args", [["up", "--once"], ["demo"], ["router"]], ids=lambda a: a[0])
def test_a_taken_port_names_listen(files: Path, args: list[str]) -> None:
    with running_router() as taken:
        out = _srs(*args, "--listen", taken, "--data-root", str(files / "var"), cwd=files) if args[0] != "router" \
            else _srs(*args, "--listen", taken, cwd=files)
    _assert_clean(out, f"cannot listen on {taken}: the port is taken")
    assert "--listen" in out.stderr


def test_demo_names_every_missing_service_in_whole_seconds() -> None:
    with running_router() as router:
        out = _srs("demo", "--connect", router, "--ready-timeout", "2")
    _assert_clean(out, f"not alive after 2 s behind {router}: recorder, kb, grounding-grasp, grounding-scan, sim, "
                       "planner, coordinator")


def test_status_with_only_the_router_lists_every_expected_service_as_not_alive() -> None:
    with running_router() as router:
        out = _srs("status", "--connect", router)
    assert out.returncode == 1 and "Traceback" not in out.stderr
    rows = {line.split("│")[1].strip(): line.split("│")[2].strip() for line in out.stdout.splitlines() if line.count("│") > 3}
    assert {name: rows.get(name) for name in ("recorder", "kb", "sim", "planner", "coordinator")} == dict.fromkeys(
        ("recorder", "kb", "sim", "planner", "coordinator"), "no")


@pytest.mark.parametrize("name, says", [
    ("empty.mcap", "is empty: not an MCAP log"),
    ("text.mcap", "is not an MCAP file"),
    ("cut.mcap", "is cut short"),
])
@pytest.mark.parametrize("command", ["log info {f}", "replay {f} --connect {nobody}", "replay {f} --verify --connect {nobody}",
                                     "replay {f} --serve kb --connect {nobody}"])
def test_bad_logs_say_what_is_wrong(files: Path, command: str, name: str, says: str) -> None:
    out = _srs(*command.format(f=files / name, nobody=NOBODY).split())
    _assert_clean(out, says)
    if name == "cut.mcap":
        assert f"srs log recover {files / name}" in out.stderr


@pytest.mark.parametrize("name", ["empty.mcap", "text.mcap"])
def test_recover_refuses_what_is_not_mcap_and_writes_nothing(files: Path, tmp_path: Path, name: str) -> None:
    out = _srs("log", "recover", str(files / name), "-o", str(tmp_path / "out.mcap"))
    _assert_clean(out, "MCAP log" if name == "empty.mcap" else "is not an MCAP file")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, says", [
    (["ground", "grasp", "--scene", "{d}/bad.json"], "bad.json"),
    (["plot", "grounding", "--scene", "{d}/bad.json", "-o", "{d}/x.png"], "bad.json"),
    (["plan", "--domain", "{d}/bad.pddl", "--problem", "{d}/bad.pddl"], "bad.pddl: line 1"),
    (["status", "--zenoh-config", "{d}/bad.json5"], "cannot read Zenoh configuration"),
    (["compose", "-o", "{d}/no/such/folder/docker-compose.yml"], "No such file or directory"),
    (["log", "recover", "{d}/cut.mcap", "-o", "{d}/no/such/folder/x.mcap"], "there is no folder"),
])
def test_bad_input_files_and_options_are_one_line(files: Path, args: list[str], says: str) -> None:
    _assert_clean(_srs(*[a.format(d=files) for a in args]), says)


@pytest.mark.parametrize("args, says", [
    (["up", "--robots", "r1,r1"], "distinct robot names"),
    (["up", "--robots", "r1,r/2"], "not a robot name"),
    (["up", "--robots", "r1,r2", "--robot", "r1"], "not both"),
    (["up", "--robots", "r1,r2", "--role", "server"], "server host runs no robot"),
    (["serve", "coordinator", "--robots", "r1,r2"], "one process per robot"),
    (["compose", "--robots", ",", "-o", "-"], "distinct robot names"),
])
def test_bad_robot_lists_are_one_line_usage_errors(args: list[str], says: str) -> None:
    _assert_clean(_srs(*args), says, code=2)


def test_log_info_in_a_pipe_prints_whole_topic_names(files: Path) -> None:
    out = _srs("log", "info", str(files / "good.mcap"))  # stdout is a pipe here, as in CI
    assert out.returncode == 0, out.stderr
    assert LONG_TOPIC in out.stdout


@pytest.mark.parametrize("name, messages", [("good.mcap", 3), ("cut.mcap", None)])
def test_recover_onto_itself_keeps_the_log(files: Path, tmp_path: Path, name: str, messages: int | None) -> None:
    """`-o` the same path once truncated the input before reading it; now the copy replaces it only when whole."""
    log = tmp_path / name
    log.write_bytes((files / name).read_bytes())
    out = _srs("log", "recover", str(log), "-o", str(log))
    assert out.returncode == 0, out.stderr
    info = _srs("log", "info", "--json", str(log))  # a complete MCAP file again, whatever it was before
    assert info.returncode == 0, info.stderr
    summary = json.loads(info.stdout)
    if messages is not None:
        assert summary["messages"] == messages and [c["topic"] for c in summary["channels"]] == [LONG_TOPIC]
    assert list(tmp_path.iterdir()) == [log]  # no temporary file left behind
