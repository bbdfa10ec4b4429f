"""A service's client rides out a callee's restart: it waits for the callee's liveliness and calls again
when that is safe (the request reached nobody, or the method is declared idempotent). Real processes,
killed for real."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

from shared.messages.backbone import SchemaReply, SchemaRequest
from shared.rpc import CallTimeout, Client, NoService
from shared.testing import rpc_client, running_service, spawn_service, stop_process, wait_alive
from shared.tests.conftest import ECHO_REGISTRY
from shared.tests.echo_service import Echo, Sleep, build
from shared.zconfig import open_client


@contextmanager
def service_client(endpoint: str, wait_s: float = 10.0) -> Iterator[Client]:
    """A client like a service's own: it waits up to `wait_s` for a restarting callee."""
    session = open_client(endpoint)
    client = Client(session, "test", restart_wait_s=wait_s)
    try:
        yield client
    finally:
        client.close()
        session.close()


class Echoes:
    """The echo service as an OS process that a test kills and starts again."""

    def __init__(self, endpoint: str, root) -> None:
        self.endpoint, self.root, self.procs = endpoint, root, []

    def start(self) -> None:
        self.procs.append(spawn_service("echo", self.endpoint, registry=ECHO_REGISTRY, data_root=self.root))
        wait_alive(self.endpoint, "echo", 30)

    def kill(self) -> None:
        os.kill(self.procs[-1].pid, signal.SIGKILL)
        self.procs[-1].wait()

    def restart_later(self, delay: float) -> threading.Thread:
        t = threading.Thread(target=lambda: (time.sleep(delay), self.procs.append(
            spawn_service("echo", self.endpoint, registry=ECHO_REGISTRY, data_root=self.root))))
        t.start()
        return t

    def stop(self) -> None:
        for p in self.procs:
            stop_process(p)


@pytest.fixture
def echoes(router, tmp_path):
    e = Echoes(router, tmp_path)
    e.start()
    yield e
    e.stop()


def test_schema_declares_idempotency(router):
    with running_service("echo", build, router), rpc_client(router) as c:
        assert c.call("echo", "_schema", SchemaRequest(method="echo"), SchemaReply).idempotent is True
        assert c.call("echo", "_schema", SchemaRequest(method="nap"), SchemaReply).idempotent is False
        assert c.idempotent("echo", "sleep") and not c.idempotent("echo", "crash")


def test_a_call_to_a_killed_service_waits_for_its_restart(echoes, router):
    with service_client(router) as c:
        assert c.call("echo", "pid", Echo(""), Echo).text == str(echoes.procs[0].pid)
        echoes.kill()
        wait_alive(router, "echo", 10, present=False)
        t = echoes.restart_later(1.0)
        # pid is not idempotent, but the request reached nobody: calling again is safe
        got = c.call("echo", "pid", Echo(""), Echo)
        t.join()
        assert got.text == str(echoes.procs[-1].pid) and c.retries == 1


def test_an_idempotent_call_whose_replier_dies_mid_call_is_retried(echoes, router):
    with service_client(router) as c:
        c.call("echo", "echo", Echo("warm"), Echo)
        threading.Timer(0.5, echoes.kill).start()
        t = echoes.restart_later(1.0)
        assert c.call("echo", "sleep", Sleep(1.5), Sleep, timeout=10) == Sleep(1.5)
        t.join()
        assert c.retries == 1


def test_a_non_idempotent_call_whose_replier_dies_mid_call_is_not_retried(echoes, router):
    with service_client(router) as c:
        c.call("echo", "echo", Echo("warm"), Echo)
        threading.Timer(0.5, echoes.kill).start()
        t = echoes.restart_later(1.0)
        with pytest.raises(NoService):
            c.call("echo", "nap", Sleep(1.5), Sleep, timeout=10)
        t.join()
        assert c.retries == 0
        assert c.call("echo", "echo", Echo("back"), Echo) == Echo("back", 1)


def test_with_retry_off_an_idempotent_call_whose_replier_dies_is_not_retried(echoes, router):
    """The caller handles the restart itself (a task whose simulator restarted must not drive again there)."""
    with service_client(router) as c:
        c.call("echo", "echo", Echo("warm"), Echo)
        threading.Timer(0.5, echoes.kill).start()
        with pytest.raises(NoService):
            c.call("echo", "sleep", Sleep(1.5), Sleep, timeout=10, retry=False)
        assert c.retries == 0


def test_a_callee_token_departure_is_told_at_once_inside_the_block_only(echoes, router):
    """`departures_told` calls its listener from the liveliness callback as the killed callee's token goes."""
    with service_client(router) as c:
        c.call("echo", "echo", Echo("warm"), Echo)
        gone = threading.Event()
        with c.departures_told("echo", gone.set):
            echoes.kill()
            assert gone.wait(5.0)
        echoes.start()
        gone.clear()
        echoes.kill()
        wait_alive(router, "echo", 10, present=False)
        assert not gone.is_set() and c.departures("echo") == 2


def test_a_timeout_is_retried_once_for_an_idempotent_method_only(router):
    with running_service("echo", build, router), service_client(router) as c:
        with pytest.raises(CallTimeout):
            c.call("echo", "sleep", Sleep(1.0), Sleep, timeout=0.4)
        assert c.retries == 1
        with pytest.raises(CallTimeout):
            c.call("echo", "nap", Sleep(1.0), Sleep, timeout=0.4)
        assert c.retries == 1


def test_a_service_that_does_not_come_back_fails_as_no_service(router):
    with service_client(router, wait_s=0.5) as c:
        with pytest.raises(NoService):
            c.call("nobody", "echo", Echo("x"), Echo)
        assert c.retries == 0
