"""A service's topics and methods live under one prefix (srs/v1/<service>/...): a topic on a method's key would put
the method's exchange records and the topic's publications in one log channel, so the framework refuses it."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import msgspec
import pytest
from mcap.writer import Writer

from shared.errors import DomainError, KeyClash
from shared.liveliness import alive_services
from shared.loopback import Echo, echo
from shared.messages.record import Exchange
from shared.recording.check import check_log
from shared.recording.topics import GENERIC_MESSAGE
from shared.service import ServiceContext
from shared.testing import rpc_client, running_service


def method_then_topic(ctx: ServiceContext) -> None:
    ctx.server.add("state", Echo, Echo, echo)
    ctx.declare_topic("state", Echo)


def topic_then_method(ctx: ServiceContext) -> None:
    ctx.declare_topic("state", Echo)
    ctx.server.add("state", Echo, Echo, echo)


@pytest.mark.parametrize("build", [method_then_topic, topic_then_method])
def test_a_topic_on_a_methods_key_stops_the_service_at_start(router: str, build: Callable[[ServiceContext], None]) -> None:
    with pytest.raises(KeyClash) as err, running_service("clash", build, router):
        pass
    assert str(err.value) == "clash: topic 'state' and method 'state' would share the key srs/v1/clash/state; rename one"
    with rpc_client(router) as client:
        assert "clash" not in alive_services(client.session)


def test_a_topic_beside_a_method_of_another_name_is_served(router: str) -> None:
    def build(ctx: ServiceContext) -> None:
        ctx.server.add("state", Echo, Echo, echo)
        ctx.declare_topic("world", Echo)
        ctx.declare_topic("viz/state", Echo)

    with running_service("apart", build, router) as ctx:
        ctx.publish("world", Echo("hi"))
        assert sorted(ctx.topics) == ["viz/state", "world"] and "state" in ctx.server.methods


def test_publishing_on_a_topic_never_declared_is_refused(router: str) -> None:
    with running_service("loose", lambda ctx: None, router) as ctx, pytest.raises(DomainError) as err:
        ctx.publish("state", Echo("hi"))
    assert str(err.value) == "loose: topic 'state' was never declared (ctx.declare_topic in the build)"


def test_srs_log_check_names_a_channel_holding_records_and_publications(tmp_path: Path) -> None:
    """A log written before the refusal (one key for the sim's `state` method and its stream) is pointed out."""
    log = tmp_path / "mixed.mcap"
    record = Exchange("f00d", "test", "sim", "state", "srs/v1/sim/state", 1, 2, 0.001, "ok", msgspec.Raw(b"{}"),
                      msgspec.Raw(b"{}"), process="sim", seq=1)
    with open(log, "wb") as f:
        writer = Writer(f)
        writer.start()
        schema = writer.register_schema("srs.Exchange.sim.state", "jsonschema", json.dumps(GENERIC_MESSAGE).encode())
        channel = writer.register_channel("srs/v1/sim/state", "json", schema)
        for n, data in enumerate([msgspec.json.encode(record), b'{"scenario": "exp1"}', b'{"scenario": "exp1"}']):
            writer.add_message(channel, log_time=n, data=data, publish_time=n)
        writer.finish()
    [check] = check_log(log)
    assert check.mixed and not check.ok
    assert check.problems == ["1 exchange records and 2 publications in one channel: a topic on a method's key"]


def test_one_process_serves_a_service_for_several_robots_each_on_its_own_keys(router: str, tmp_path: Path) -> None:
    """open_fleet_service: a context per robot (its own name, methods, token and _health) over one session, the
    builds sharing `ctx.shared` (the sim's one world); closing it takes every robot's service away."""
    from shared.messages.backbone import Health, HealthRequest
    from shared.service import open_fleet_service

    built: list[tuple[str, tuple[str, ...], int]] = []

    def build(ctx: ServiceContext) -> None:
        world = ctx.shared.setdefault("world", [])
        world.append(ctx.name)
        built.append((ctx.name, ctx.robots, id(world)))
        ctx.server.add("echo", Echo, Echo, lambda r: Echo(f"{ctx.name}: {r.text}", len(world)))

    group = open_fleet_service("body", build, ("r1", "r2"), router, data_root=tmp_path, robot_services=("body",))
    try:
        assert [b[:2] for b in built] == [("body/r1", ("r1", "r2")), ("body/r2", ("r1", "r2"))] and len({b[2] for b in built}) == 1
        with rpc_client(router) as client:
            assert {"body/r1", "body/r2"} <= alive_services(client.session) and "body" not in alive_services(client.session)
            assert client.call("body/r2", "echo", Echo("hi"), Echo, timeout=10).text == "body/r2: hi"
            health = client.call("body/r1", "_health", HealthRequest(), Health, timeout=10)
            assert health.service == "body/r1" and health.instance == group.instance and "echo" in health.methods
    finally:
        group.close()
    with rpc_client(router) as client:
        assert not {"body/r1", "body/r2"} & alive_services(client.session)
    assert {p.name for p in (tmp_path / "body").iterdir()} == {"r1", "r2"}  # each robot its own state folder


def test_a_robot_whose_build_fails_takes_the_whole_process_down(router: str, tmp_path: Path) -> None:
    from shared.service import open_fleet_service

    def build(ctx: ServiceContext) -> None:
        ctx.server.add("echo", Echo, Echo, echo)
        if ctx.name == "body/r2":
            raise DomainError("no room for r2")

    with pytest.raises(DomainError, match="no room for r2"):
        open_fleet_service("body", build, ("r1", "r2"), router, data_root=tmp_path)
    with rpc_client(router) as client:  # r1, built first, is gone too: no half a fleet
        assert not {"body/r1", "body/r2"} & alive_services(client.session)
