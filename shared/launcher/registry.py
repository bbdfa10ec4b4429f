"""The list of services is data: services/services.toml, plus the backbone's recorder."""

from __future__ import annotations

import importlib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from shared.service import Build

DEFAULT_REGISTRY = Path(__file__).resolve().parents[2] / "services" / "services.toml"
RECORDER = "recorder"
ENV_PARENT_PID = "SRS_PARENT_PID"  # set by the launcher: its children watch it and leave when it dies
HOSTS = ("robot", "server")  # where a service runs when the robot and the server are two hosts


@dataclass(frozen=True)
class ServiceSpec:
    """One service: its name, its build function (module:function), fixed options, whether it keeps no state
    (so it may run as several replicas), which host of a robot + server deployment runs it, and (a robot's
    service) whether one process serves every robot of a fleet on the host (the sim: their bodies in one world)."""

    name: str
    target: str
    options: dict[str, str] = field(default_factory=dict)
    stateless: bool = False
    host: str = "server"
    one_for_fleet: bool = False

    def load(self) -> Build:
        """Import the build function."""
        module, _, func = self.target.partition(":")
        return getattr(importlib.import_module(module), func)


def load_registry(path: Path = DEFAULT_REGISTRY, with_recorder: bool = True) -> list[ServiceSpec]:
    """The services of a registry file, the recorder first."""
    data = tomllib.loads(path.read_text())
    specs = [ServiceSpec(s["name"], s["target"], {k: str(v) for k, v in s.get("options", {}).items()},
                         bool(s.get("stateless", False)), str(s.get("host", "server")), bool(s.get("one_for_fleet", False)))
             for s in data.get("service", [])]
    if bad := [s.name for s in specs if s.host not in HOSTS]:
        raise ValueError(f"{path}: host must be one of {', '.join(HOSTS)} (services {', '.join(bad)})")
    if bad := [s.name for s in specs if s.one_for_fleet and s.host != "robot"]:
        raise ValueError(f"{path}: one_for_fleet is for robot services only (services {', '.join(bad)})")
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: duplicate service names in {names}")
    if with_recorder:
        specs.insert(0, ServiceSpec(RECORDER, "shared.recording.recorder:build"))
    return specs


def find(specs: list[ServiceSpec], name: str) -> ServiceSpec:
    """The spec called `name`; ValueError lists the known ones."""
    for s in specs:
        if s.name == name:
            return s
    raise ValueError(f"unknown service {name!r}; known: {', '.join(s.name for s in specs)}")
