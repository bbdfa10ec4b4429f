"""No Docker engine runs here: keep docker-compose.yml true by checking it against the launcher."""

from __future__ import annotations

from pathlib import Path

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
        assert container["depends_on"] == ["router"] and container["volumes"]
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
