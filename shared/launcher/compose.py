"""The compose file is derived from the same registry and command builder as the launcher, so the two
cannot drift: `srs compose` writes docker-compose.yml and a test checks the committed file against it.

`--role robot|server` writes one host's file of a two-host deployment (deploy/): the services of that host
and a router that, on the robot, connects to the server's router; replicas are `deploy.replicas`, each
container taking a random instance id of its own.

Every container runs the one image, rebuilt by `up` (pull_policy: build, so nothing is pulled and a code change
is never run stale); each holds its state on a named volume; each says it is healthy once `srs status` sees it
alive, and a container starts only when those it depends on are healthy. The router's port is published only
by the override file PUBLISH_FILE (`docker compose -f docker-compose.yml -f docker-compose.publish.yml up`),
so a local `srs up` on 7447 does not collide with it."""

from __future__ import annotations

from typing import Any

from shared.launcher.deployment import Instance, for_role, instances
from shared.launcher.registry import RECORDER, ServiceSpec
from shared.launcher.roles import Role
from shared.launcher.supervisor import service_command

ROUTER_ENDPOINT = "tcp/router:7447"
# The robot host's router reaches the server's through this; `docker compose` refuses to start without it.
SERVER_ROUTER = "tcp/${SRS_SERVER_HOST:?set SRS_SERVER_HOST to the server host's address}:7447"
DATA = "/data"
PUBLISH_FILE = "docker-compose.publish.yml"
# The host port the override publishes the router on; SRS_ROUTER_PORT changes it.
PUBLISHED_PORT = "127.0.0.1:${SRS_ROUTER_PORT:-7447}:7447"
HEALTH_TIMING = {"interval": "5s", "timeout": "10s", "retries": 12, "start_period": "120s"}


def _healthcheck(*names: str, endpoint: str) -> dict[str, Any]:
    """Healthy while `srs status` sees every one of `names` alive behind `endpoint` (it exits 1 otherwise)."""
    services = [w for n in names for w in ("--service", n)]
    return {"test": ["CMD", "srs", "status", "--connect", endpoint, *services, "--json"], **HEALTH_TIMING}


def _healthy(names: list[str]) -> dict[str, Any]:
    """depends_on: start only once each of `names` is healthy."""
    return {n: {"condition": "service_healthy"} for n in names}
SECRETS = "/run/secrets"  # where compose mounts a container's secrets


def _volume(service: str) -> str:
    """The named volume a service keeps its state in: the recorder's is the logs."""
    return "logs" if service == RECORDER else service


def compose_document(specs: list[ServiceSpec], task: list[str] | None = None, role: Role = "all",
                     replicas: dict[str, int] | None = None, secure: str | None = None,
                     robots: tuple[str, ...] = ()) -> dict[str, Any]:
    """A router container, one container per service (the launcher's command), optional one-shot task client.

    With a `role`, only that host's services; the server's router listens on every interface of its host
    (the robot connects to it), the robot's connects to SERVER_ROUTER. With `secure` (the host directory made by
    `srs secure init DIR`) the router listens with --secure instead of --insecure, and every container gets only
    its own credentials, as compose secrets. With `robots`, several robots in one world: the launcher's processes
    (deployment.instances), a container each, named <service> or <service>-<robot>."""
    image = {"build": ".", "image": "srs-zenoh:latest", "pull_policy": "build", "environment": {"SRS_DATA": DATA}}
    # Inside the compose network the router must listen beyond loopback; the host reaches it only through the
    # loopback port of the publish override (or, for a two-host deployment, deploy/'s server port).
    router = ["srs", "router", "--listen", "tcp/0.0.0.0:7447", *(["--secure", SECRETS] if secure else ["--insecure"])] + (
        ["--peer-router", SERVER_ROUTER] if role == "robot" else [])
    services: dict[str, Any] = {
        "router": {**image, "command": router, "healthcheck": _healthcheck("router", endpoint="tcp/127.0.0.1:7447")},
    }
    if role == "server":  # the robot host's router connects to this one
        services["router"]["ports"] = ["7447:7447"]
    specs = for_role(specs, role)
    volumes: dict[str, dict[str, Any]] = {}
    for s in specs:
        for inst in instances([s], robots=robots) if robots else [Instance(s, "1", 1)]:
            name = s.name if inst.robot is None else f"{s.name}-{inst.robot}"
            state = _volume(s.name) if inst.robot is None else f"{s.name}/{inst.robot}"
            cmd = service_command(s.name, ROUTER_ENDPOINT, data_root=None, robot=inst.robot, robots=inst.robots) + [
                "--data-root", DATA, "--connect-timeout", "-1"]
            volume = f"srs-{state.replace('/', '-')}"
            services[name] = {**image, "command": cmd, "depends_on": _healthy(["router"]), "restart": "on-failure",
                              "volumes": [f"{volume}:{DATA}/{state}"], "healthcheck": _healthcheck(*inst.services, endpoint=ROUTER_ENDPOINT)}
            volumes[volume] = {}
            if (n := (replicas or {}).get(s.name, 1)) > 1:
                services[name]["deploy"] = {"replicas": n}
    if task is not None:
        services["task"] = {**image, "command": task, "depends_on": _healthy([n for n in services if n != "router"]), "restart": "no",
                            "volumes": ["srs-logs:/data/logs", "srs-demo:/data/demo"]}
    if task is not None:
        volumes["srs-demo"] = {}  # the task's pictures
    doc = {"name": "srs", "services": services, "volumes": volumes}
    if secure:
        _add_secrets(doc, secure)
    return doc


def _add_secrets(doc: dict[str, Any], directory: str) -> None:
    """Give each container the CA certificate and its own certificate and key (the task client is the operator)."""
    secrets: dict[str, Any] = {"ca.pem": {"file": f"{directory}/ca.pem"}}
    for name, service in doc["services"].items():
        identity = "operator" if name == "task" else name
        for part in ("pem", "key"):
            secrets[f"{identity}.{part}"] = {"file": f"{directory}/{identity}.{part}"}
        service["secrets"] = ["ca.pem", f"{identity}.pem", f"{identity}.key"]
        service["environment"] = {**service["environment"], "SRS_SECURE": SECRETS, "SRS_IDENTITY": identity}
    doc["secrets"] = secrets


def publish_document() -> dict[str, Any]:
    """The override that publishes the router's port on the host's loopback (opt-in: see the module docstring)."""
    return {"services": {"router": {"ports": [PUBLISHED_PORT]}}}


def render_yaml(doc: dict[str, Any]) -> str:
    import yaml

    class NoAliases(yaml.SafeDumper):
        def ignore_aliases(self, data: Any) -> bool:
            return True

    header = "# Generated by `srs compose` from services/services.toml: the same commands as `srs up`. Do not edit.\n"
    return header + yaml.dump(doc, Dumper=NoAliases, sort_keys=False, default_flow_style=None, width=120)
