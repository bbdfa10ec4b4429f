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
