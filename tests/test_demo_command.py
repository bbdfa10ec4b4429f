"""`make demo` and the compose file's one-shot task run the same demo, apart from where the system is: the task
connects to the compose router and waits for every service; make demo starts its own set."""

from __future__ import annotations

from pathlib import Path

import yaml

from shared.backbone_cli import TASK_COMMAND
from shared.launcher.compose import ROUTER_ENDPOINT
from shared.launcher.registry import DEFAULT_REGISTRY, load_registry

ROOT = Path(__file__).resolve().parents[1]


def make_demo_command() -> list[str]:
    """The command of the Makefile's demo recipe, without the venv's bin prefix."""
    lines = (ROOT / "Makefile").read_text().splitlines()
    recipe = lines[next(i for i, line in enumerate(lines) if line.startswith("demo:")) + 1]
    assert recipe.startswith("\t"), "the demo target has no recipe line"
    words = recipe.split()
    return [words[0].rsplit("/", 1)[-1], *words[1:]]


def test_make_demo_and_the_compose_task_run_the_same_demo() -> None:
    assert TASK_COMMAND is not None
    i = TASK_COMMAND.index("--connect")
    assert TASK_COMMAND[i + 1] == ROUTER_ENDPOINT
    assert make_demo_command() == TASK_COMMAND[:i] + TASK_COMMAND[i + 2:]
    assert TASK_COMMAND[:2] == ["srs", "demo"]


def test_the_compose_task_waits_for_every_service_and_keeps_the_log() -> None:
    task = yaml.safe_load((ROOT / "docker-compose.yml").read_text())["services"]["task"]
    assert task["command"] == TASK_COMMAND
    assert set(task["depends_on"]) == {s.name for s in load_registry(DEFAULT_REGISTRY)}
    assert task["restart"] == "no" and "srs-logs:/data/logs" in task["volumes"]
