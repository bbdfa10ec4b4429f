"""Typed RPC over a real Zenoh router on loopback."""

from __future__ import annotations

import threading
import time
from typing import Any

import msgspec
import pytest

from shared.rpc import CallTimeout, NoService, RemoteError
from shared.rpc.meta import CallMeta, ReplyMeta, encode
from shared.testing import rpc_client, running_service
from shared.tests.echo_service import Echo, Sleep, build
from shared.zconfig import open_client


def test_round_trip(router):
    with running_service("echo", build, router), rpc_client(router) as c:
        assert c.call("echo", "echo", Echo("hi", 41), Echo) == Echo("hi", 42)


def test_typed_error_carries_code_and_message(router):
    with running_service("echo", build, router), rpc_client(router) as c:
        with pytest.raises(RemoteError) as e:
            c.call("echo", "missing", Echo("milk"), Echo)
        assert (e.value.code, e.value.message) == ("not_found", "no such thing: milk")


def test_handler_exception_is_internal_and_service_survives(router):
    with running_service("echo", build, router), rpc_client(router) as c:
        with pytest.raises(RemoteError) as e:
            c.call("echo", "crash", Echo("x"), Echo)
        assert e.value.code == "internal" and "boom" in e.value.message
        assert c.call("echo", "echo", Echo("a"), Echo).n == 1


def test_timeout_is_not_no_service(router):
    with running_service("echo", build, router), rpc_client(router) as c:
        with pytest.raises(CallTimeout):
            c.call("echo", "sleep", Sleep(2.0), Sleep, timeout=0.3)


def test_no_service_is_fast_and_distinct(router):
    with rpc_client(router) as c:
        t = time.monotonic()
        with pytest.raises(NoService):
            c.call("nobody", "echo", Echo("x"), Echo, timeout=5.0)
        assert time.monotonic() - t < 4.0  # zero replies end the query; it does not wait for the timeout


@pytest.mark.parametrize("payload, field", [
    (b'{"text": 3}', "$.text"),
    (b'{"text": "a", "n": "two"}', "$.n"),
    (b'{"text": "a", "bogus": 1}', "bogus"),
    (b"{not json", "malformed"),
])
def test_bad_payload_gets_bad_request_naming_the_field(router, payload, field):
    with running_service("echo", build, router), rpc_client(router) as c:
        with pytest.raises(RemoteError) as e:
            c.call_raw("echo", "echo", payload, Echo)
        assert e.value.code == "bad_request" and field in e.value.message
        assert c.call("echo", "echo", Echo("still"), Echo) == Echo("still", 1)


def test_reply_attachment_echoes_request_id_caller_and_send_time(router):
    with running_service("echo", build, router):
        s = open_client(router)
        try:
            call = CallMeta("abc123", "tester", 1234567)
            replies = list(s.get("srs/v1/echo/echo", payload=encode(Echo("x")), attachment=encode(call), timeout=5))
            meta = msgspec.json.decode(replies[0].ok.attachment.to_bytes(), type=ReplyMeta)
            assert (meta.id, meta.caller, meta.sent_ns) == ("abc123", "tester", 1234567)
            assert meta.server_ms >= 0
        finally:
            s.close()


def test_32_concurrent_clients_get_their_own_replies(router):
    errors: list[str] = []
    with running_service("echo", build, router):
        def worker(i: int) -> None:
            with rpc_client(router, caller=f"c{i}") as c:
                for j in range(20):
                    got = c.call("echo", "echo", Echo(f"{i}-{j}", j), Echo, timeout=10)
                    if got != Echo(f"{i}-{j}", j + 1):
                        errors.append(f"{i}-{j}: {got}")
        threads = [threading.Thread(target=worker, args=(i,)) for i in range(32)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert errors == []


def test_slow_handler_does_not_block_other_calls(router):
    with running_service("echo", build, router), rpc_client(router) as c:
        t = threading.Thread(target=lambda: c.call("echo", "sleep", Sleep(1.5), Sleep, timeout=5))
        t.start()
        time.sleep(0.1)
        start = time.monotonic()
        assert c.call("echo", "echo", Echo("quick"), Echo).n == 1
        assert time.monotonic() - start < 1.2
        t.join()


def test_builtin_health_and_schema(router):
    from shared.messages.backbone import Health, HealthRequest, SchemaReply, SchemaRequest

    with running_service("echo", build, router), rpc_client(router) as c:
        h = c.call("echo", "_health", HealthRequest(), Health)
        assert h.service == "echo" and "echo" in h.methods
        s = c.call("echo", "_schema", SchemaRequest(method="echo"), SchemaReply)
        assert s.request["type"] == "object" and "text" in s.request["properties"]
        with pytest.raises(RemoteError) as e:
            c.call("echo", "_schema", SchemaRequest(method="nope"), SchemaReply)
        assert e.value.code == "not_found"


def test_zenoh_callback_thread_is_never_used_for_handlers(router):
    seen: list[str] = []

    def build_probe(ctx):
        ctx.server.add("who", Echo, Echo, lambda r: (seen.append(threading.current_thread().name), r)[1])

    with running_service("probe", build_probe, router), rpc_client(router) as c:
        c.call("probe", "who", Echo("x"), Echo)
    assert seen and seen[0].startswith("probe-rpc-")


class Bag(msgspec.Struct, forbid_unknown_fields=True):
    items: dict[str, Any]


@pytest.mark.parametrize("payload, words", [
    (b'{"items": {"a": ' + b"[" * 10_000 + b"]" * 10_000 + b"}}", "nested too deeply"),
    (b'{"items": {"a": "' + b"x" * (2 << 20) + b'"}}', "takes at most"),
])
def test_deep_nesting_and_oversized_requests_are_bad_requests(router, payload, words):
    def build_bag(ctx):
        ctx.server.add("bag", Bag, Bag, lambda r: r)

    with running_service("bag", build_bag, router), rpc_client(router) as c:
        with pytest.raises(RemoteError) as e:
            c.call_raw("bag", "bag", payload, Bag)
        assert e.value.code == "bad_request" and words in e.value.message
        assert c.call("bag", "bag", Bag({"a": [1]}), Bag) == Bag({"a": [1]})


class Reach(msgspec.Struct, forbid_unknown_fields=True):
    x: float
    scale: float = 1.0


@pytest.mark.parametrize("payload", [b'{"x": 1e308}', b'{"x": -1e308}', b'{"x": 1, "scale": 1e7}'])
def test_numbers_beyond_any_real_quantity_are_refused_at_the_door(router, payload):
    with running_service("calc", lambda ctx: ctx.server.add("scale", Reach, Reach, lambda r: Reach(r.x * r.scale)),
                         router), rpc_client(router) as c:
        with pytest.raises(RemoteError) as e:
            c.call_raw("calc", "scale", payload, Reach)
        assert e.value.code == "bad_request" and "within" in e.value.message


def test_a_reply_that_breaks_its_own_type_is_never_sent(router):
    def build_calc(ctx):
        ctx.server.add("blow_up", Reach, Reach, lambda r: Reach(r.x * 1e303))  # 1e6 * 1e303 is an infinity

    with running_service("calc", build_calc, router), rpc_client(router) as c:
        assert c.call("calc", "blow_up", Reach(1e-303), Reach).x == pytest.approx(1.0)
        with pytest.raises(RemoteError) as e:
            c.call("calc", "blow_up", Reach(1e6), Reach)
        assert e.value.code == "internal" and "breaks its own type" in e.value.message
