"""What one `srs up` (or one host's compose file) runs: which services for which host role, how many
instances of each. Shared by the launcher and `srs compose`, so the two deploy the same processes.

Only services the registry marks `stateless` may have replicas: the KB and the simulator each own one
copy of the world (the store on disk, the physics), so a second writer would fork it (README.md).

Several robots on one host (`--robots r1,r2`): each robot service runs once per robot as <name>/<robot>, but one
the registry marks `one_for_fleet` (the sim) runs once for them all, serving every robot's keys from one world.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from shared.errors import BadOptions
from shared.launcher.registry import ServiceSpec
from shared.launcher.roles import Role

ROBOT_NAME = r"[A-Za-z0-9_][A-Za-z0-9_-]{0,31}"
"""A robot's name is one key chunk (srs/v1/<service>/<robot>/...)."""


@dataclass(frozen=True)
class Instance:
    """One process to run: a service and its instance id among its replicas."""

    spec: ServiceSpec
    instance: str
    replicas: int
    robot: str | None = None  # the robot it belongs to (its services are then <name>/<robot>)
    robots: tuple[str, ...] = ()  # the robots one process serves (a one_for_fleet service): <name>/<robot> each

    @property
    def service(self) -> str:
        """The name it serves as: the spec's, or <name>/<robot> for a robot's own service in a fleet (and
        <name>/<r1>+<r2> for the process serving several robots)."""
        if self.robots:
            return f"{self.spec.name}/{'+'.join(self.robots)}"
        return f"{self.spec.name}/{self.robot}" if self.robot and self.spec.host == "robot" else self.spec.name

    @property
    def services(self) -> list[str]:
        """Every name it serves as (one per robot for a process serving several)."""
        return [f"{self.spec.name}/{r}" for r in self.robots] if self.robots else [self.service]

    @property
    def label(self) -> str:
        """How logs and status name it: the service, plus #N when it has replicas."""
        return self.service if self.replicas == 1 else f"{self.service}#{self.instance}"


def parse_replicas(text: str, specs: list[ServiceSpec]) -> dict[str, int]:
    """`grounding-grasp=3,planner=2` -> {"grounding-grasp": 3, "planner": 2}; BadOptions for a bad entry."""
    known = {s.name: s for s in specs}
    out: dict[str, int] = {}
    for item in filter(None, (p.strip() for p in text.split(","))):
        name, sep, count = item.partition("=")
        if not sep or not count.strip().isdigit() or int(count) < 1:
            raise BadOptions(f"--replicas: {item!r} is not NAME=N with N >= 1")
        if name not in known:
            raise BadOptions(f"--replicas: unknown service {name!r}; known: {', '.join(known)}")
        if not known[name].stateless:
            raise BadOptions(f"--replicas: {name} keeps state (a single writer) and cannot be replicated; "
                             f"stateless: {', '.join(s.name for s in specs if s.stateless)}")
        out[name] = int(count)
    return out


def for_role(specs: list[ServiceSpec], role: Role) -> list[ServiceSpec]:
    """The services a host of `role` runs: all of them, or those whose registry `host` is the role."""
    return list(specs) if role == "all" else [s for s in specs if s.host == role]


def parse_robots(text: str) -> tuple[str, ...]:
    """`r1,r2` -> ("r1", "r2"): distinct robot names, each one key chunk (letters, digits, - and _); BadOptions if not."""
    names = tuple(filter(None, (p.strip() for p in text.split(","))))
    if bad := [n for n in names if not re.fullmatch(ROBOT_NAME, n)]:
        raise BadOptions(f"--robots: {', '.join(map(repr, bad))} not a robot name (letters, digits, - and _)")
    if not names or len(set(names)) != len(names):
        raise BadOptions(f"--robots: give distinct robot names, e.g. r1,r2 (got {text!r})")
    return names


def instances(specs: list[ServiceSpec], replicas: dict[str, int] | None = None, robot: str | None = None,
              robots: tuple[str, ...] = ()) -> list[Instance]:
    """Every process to start, replicas numbered from 1; with `robots`, each robot service once per robot (one
    process for all of them if it is one_for_fleet)."""
    counts = replicas or {}
    out = []
    for s in specs:
        if robots and s.host == "robot":
            out += [Instance(s, "1", 1, robots=robots)] if s.one_for_fleet else [Instance(s, "1", 1, r) for r in robots]
        else:
            out += [Instance(s, str(i), counts.get(s.name, 1), robot) for i in range(1, counts.get(s.name, 1) + 1)]
    return out
