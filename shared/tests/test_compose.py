"""No Docker engine runs here: keep docker-compose.yml true by checking it against the launcher."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from shared.backbone_cli import TASK_COMMAND
from shared.launcher.compose import compose_document, render_yaml
from shared.launcher.registry import DEFAULT_REGISTRY, load_registry
from shared.launcher.supervisor import service_command

ROOT = Path(__file__).resolve().parents[2]
COMPOSE = ROOT / "docker-compose.yml"


def _normalise(cmd: list[str]) -> list[str]:
    """A command with the values that differ by deployment (endpoint, data root, retry) taken out."""
    out, skip = [], False
    for word in cmd:
        if skip:
            skip = False
            continue
        if word in ("--connect", "--data-root", "--connect-timeout", "--registry"):
            skip = True
            continue
        out.append(word)
    return out


def test_compose_starts_exactly_the_launchers_services_with_the_same_commands():
    doc = yaml.safe_load(COMPOSE.read_text())
    specs = load_registry(DEFAULT_REGISTRY)
    services = doc["services"]
    assert set(services) - {"router", "task"} == {s.name for s in specs}
    for s in specs:
        container = services[s.name]
        assert _normalise(container["command"]) == _normalise(service_command(s.name, "tcp/x:1"))
        cmd = container["command"]
        assert cmd[cmd.index("--connect") + 1] == "tcp/router:7447"  # explicit endpoint: no multicast across Docker
        assert cmd[cmd.index("--connect-timeout") + 1] == "-1"  # keep retrying: start order does not matter
        assert container["depends_on"] == {"router": {"condition": "service_healthy"}} and container["volumes"]
    assert services["router"]["command"][:2] == ["srs", "router"]


def test_compose_file_is_the_generated_one():
    assert COMPOSE.read_text() == render_yaml(compose_document(load_registry(DEFAULT_REGISTRY), task=TASK_COMMAND)), \
        "docker-compose.yml is stale: run `srs compose`"


def test_every_service_keeps_its_state_on_a_named_volume():
    doc = yaml.safe_load(COMPOSE.read_text())
    declared = set(doc["volumes"])
    assert "srs-logs" in declared
    for name, c in doc["services"].items():
        for v in c.get("volumes", []):
            assert v.split(":")[0] in declared, f"{name} mounts undeclared volume {v}"


DEPLOY = {"robot": (ROOT / "deploy" / "robot.yml", ""), "server": (ROOT / "deploy" / "server.yml", "grounding-grasp=2,planner=2")}


def test_the_two_host_files_are_the_generated_ones_and_split_the_services():
    from shared.launcher.deployment import parse_replicas

    specs = load_registry(DEFAULT_REGISTRY)
    seen: set[str] = set()
    for role, (path, replicas) in DEPLOY.items():
        doc = compose_document(specs, role=role, replicas=parse_replicas(replicas, specs))
        assert path.read_text() == render_yaml(doc), f"{path} is stale: run `srs compose --role {role}`"
        names = set(doc["services"]) - {"router"}
        assert names and not names & seen
        seen |= names
    assert seen == {s.name for s in specs}
    robot = yaml.safe_load(DEPLOY["robot"][0].read_text())["services"]
    assert set(robot) == {"router", "sim", "coordinator"}
    assert "--peer-router" in robot["router"]["command"]  # router to router, robot to server
    server = yaml.safe_load(DEPLOY["server"][0].read_text())["services"]
    assert server["grounding-grasp"]["deploy"] == {"replicas": 2} and "deploy" not in server["kb"]


def test_replicas_of_a_stateful_service_are_refused_in_one_line():
    import pytest

    from shared.errors import BadOptions
    from shared.launcher.deployment import parse_replicas

    specs = load_registry(DEFAULT_REGISTRY)
    assert parse_replicas("grounding-grasp=3, planner=2", specs) == {"grounding-grasp": 3, "planner": 2}
    for bad, why in [("kb=2", "single writer"), ("sim=2", "single writer"), ("nope=2", "unknown"), ("planner=0", "N >= 1"),
                     ("planner", "N >= 1")]:
        with pytest.raises(BadOptions, match=why):
            parse_replicas(bad, specs)


FLEET = ROOT / "deploy" / "fleet.yml"


def test_the_fleet_file_is_the_generated_one_one_sim_for_every_robot_a_coordinator_each():
    from shared.launcher.deployment import instances

    specs = load_registry(DEFAULT_REGISTRY)
    assert FLEET.read_text() == render_yaml(compose_document(specs, robots=("r1", "r2"))), \
        "deploy/fleet.yml is stale: run `srs compose --robots r1,r2 -o deploy/fleet.yml`"
    services = yaml.safe_load(FLEET.read_text())["services"]
    assert set(services) == {"router", *(s.name for s in specs if s.host == "server"), "sim", "coordinator-r1", "coordinator-r2"}
    for inst in instances(specs, robots=("r1", "r2")):  # the launcher's processes, the same commands
        name = inst.spec.name if inst.robot is None else f"{inst.spec.name}-{inst.robot}"
        assert _normalise(services[name]["command"]) == _normalise(service_command(inst.spec.name, "tcp/x:1", robot=inst.robot,
                                                                                    robots=inst.robots))
        test = services[name]["healthcheck"]["test"]
        assert [test[k + 1] for k, w in enumerate(test) if w == "--service"] == inst.services
    assert services["sim"]["command"][services["sim"]["command"].index("--robots") + 1] == "r1,r2"
    assert len({c["volumes"][0] for c in services.values() if "volumes" in c}) == len(services) - 1  # each its own state


COMPOSE_SCHEMA = ROOT / "tests" / "data" / "compose-spec.json"  # origin: tests/data/README.md


@pytest.mark.parametrize("path", [COMPOSE, ROOT / "docker-compose.publish.yml", ROOT / "docker-compose.secure.yml",
                                  *(p for p, _ in DEPLOY.values()), FLEET],
                         ids=lambda p: p.name)
def test_every_generated_file_follows_the_compose_specification(path: Path) -> None:
    import jsonschema

    schema = json.loads(COMPOSE_SCHEMA.read_text())
    errors = sorted(jsonschema.Draft7Validator(schema).iter_errors(yaml.safe_load(path.read_text())), key=str)
    assert not errors, "\n".join(f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in errors)


def test_the_schema_catches_a_broken_file() -> None:
    """The check can fail: a healthcheck condition compose does not know is refused."""
    import jsonschema

    doc = yaml.safe_load(COMPOSE.read_text())
    doc["services"]["kb"]["depends_on"]["router"]["condition"] = "service_ready"
    assert list(jsonschema.Draft7Validator(json.loads(COMPOSE_SCHEMA.read_text())).iter_errors(doc))


def test_one_image_rebuilt_by_up_healthy_when_alive_and_started_in_health_order():
    services = yaml.safe_load(COMPOSE.read_text())["services"]
    for name, c in services.items():
        assert (c["build"], c["image"], c["pull_policy"]) == (".", "srs-zenoh:latest", "build"), name
        if name != "task":
            test = c["healthcheck"]["test"]
            assert test[:3] == ["CMD", "srs", "status"] and test[test.index("--service") + 1] == name
    assert all(d == {"condition": "service_healthy"} for d in services["task"]["depends_on"].values())
    assert set(services["task"]["depends_on"]) == set(services) - {"router", "task"}


def test_the_router_port_is_published_only_by_the_override():
    assert "ports" not in yaml.safe_load(COMPOSE.read_text())["services"]["router"]  # no clash with a local srs up
    override = yaml.safe_load((ROOT / "docker-compose.publish.yml").read_text())
    assert override == {"services": {"router": {"ports": ["127.0.0.1:${SRS_ROUTER_PORT:-7447}:7447"]}}}


def test_the_dockerfile_leaves_no_anonymous_volume_and_installs_the_pinned_versions():
    lines = [line.split() for line in (ROOT / "Dockerfile").read_text().splitlines() if line and not line.startswith("#")]
    assert not [w for w in lines if w[0] == "VOLUME"]
    assert any(w[0] == "COPY" and "constraints.txt" in w for w in lines)
    assert any(w[:2] == ["RUN", "pip"] and "-c" in w and "constraints.txt" in w for w in lines)


def test_the_health_check_command_says_whether_a_service_is_alive():
    """What each container's healthcheck runs, against a real router: the router's own token, then a service."""
    import subprocess
    import sys

    from shared.testing import free_port, stop_process

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    proc = subprocess.Popen([sys.executable, "-m", "shared.cli", "router", "--listen", endpoint], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert proc.stdout is not None and "router listening" in proc.stdout.readline()

        def health(name: str) -> int:
            return subprocess.run([sys.executable, "-m", "shared.cli", "status", "--connect", endpoint, "--service", name,
                                   "--json"], capture_output=True, timeout=60).returncode

        assert health("router") == 0 and health("kb") == 1
    finally:
        stop_process(proc)


def test_several_robots_on_one_host_run_one_sim_for_all_and_a_coordinator_each():
    from shared.launcher.deployment import instances

    specs = load_registry(DEFAULT_REGISTRY)
    fleet = {i.label: i.services for i in instances(specs, robots=("r1", "r2", "r3"))}
    assert fleet["sim/r1+r2+r3"] == ["sim/r1", "sim/r2", "sim/r3"]
    assert fleet["coordinator/r2"] == ["coordinator/r2"] and fleet["kb"] == ["kb"] and len(fleet) == len(specs) + 2
    assert [i.label for i in instances(specs)] == [s.name for s in specs]  # one robot: as before


def test_status_gives_each_robot_of_a_process_serving_several_a_row_of_its_own(capsys):
    from shared.launcher.status import render

    sim = {"name": "sim/r1+r2", "pid": 42, "state": "running", "uptime_s": 1.0, "restarts": 3, "serves": ["sim/r1", "sim/r2"]}
    render({"endpoint": "tcp/x:1", "alive": ["sim/r1", "sim/r2"], "instances": [], "expected": ["sim/r1", "sim/r2"],
            "health": {}, "launcher": {"processes": [sim]}})
    rows = [line for line in capsys.readouterr().out.splitlines() if "sim/" in line]
    assert len(rows) == 2 and all("yes" in r and "42" in r and " 3 " in r for r in rows), rows  # no "sim/r1+r2 no" row
