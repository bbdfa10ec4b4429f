"""What one `srs up` (or one host's compose file) runs: which services for which host role, how many
instances of each. Shared by the launcher and `srs compose`, so the two deploy the same processes.

Only services the registry marks `stateless` may have replicas: the KB and the simulator each own one
copy of the world (the store on disk, the physics), so a second writer would fork it (README.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from shared.errors import BadOptions
from shared.launcher.registry import ServiceSpec
from shared.launcher.roles import Role


@dataclass(frozen=True)
class Instance:
    """One process to run: a service and its instance id among its replicas."""

    spec: ServiceSpec
    instance: str
    replicas: int
    robot: str | None = None  # the robot it belongs to (its services are then <name>/<robot>)

    @property
    def service(self) -> str:
        """The name it serves as: the spec's, or <name>/<robot> for a robot's own service in a fleet."""
        return f"{self.spec.name}/{self.robot}" if self.robot and self.spec.host == "robot" else self.spec.name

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


def instances(specs: list[ServiceSpec], replicas: dict[str, int] | None = None, robot: str | None = None) -> list[Instance]:
    """Every process to start, replicas numbered from 1."""
    counts = replicas or {}
    return [Instance(s, str(i), counts.get(s.name, 1), robot) for s in specs for i in range(1, counts.get(s.name, 1) + 1)]
