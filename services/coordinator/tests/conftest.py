"""Fixtures: every real service in this process on one loopback router (KB on a temp store), a client, the
coordinator's event stream, and the one fault injected into the simulator (refused grasps); and the same system
with a paced simulator (PACE), whose moves take wall time and can be paused between, preempted and stopped for real."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import msgspec
import pytest

from services.coordinator.service import build as coordinator
from shared.keys import topic_key
from shared.messages.coordinator import TaskEvent
from shared.rpc import Client, RpcError
from shared.service import ServiceContext
from shared.testing import registered_build, rpc_client, running_router, running_service

PACE = 5.0
"""Real-time factor of the paced simulator: a move of a few metres takes a few wall seconds."""


@dataclass
class SimFaults:
    """The tests' only injected fault, for what the real simulator cannot be made to do: the next `failing_grasps`
    grasps are refused as out of reach. Every sim call is counted."""

    failing_grasps: int = 0
    sim_calls: list[str] = field(default_factory=list)

    def wrap(self, method: str, handler: Callable[[Any], Any]) -> Callable[[Any], Any]:
        """Count every sim call; refuse grasps while some are to fail."""

        def faulty(req: Any) -> Any:
            if method == "grasp" and self.failing_grasps > 0:
                self.failing_grasps -= 1
                raise RpcError("unreachable", "injected grasp failure")
            reply = handler(req)
            self.sim_calls.append(method)
            return reply

        return faulty


def faulty_sim(faults: SimFaults) -> Callable[[ServiceContext], None]:
    """The real sim service, its methods registered through the faults."""

    def build(ctx: ServiceContext) -> None:
        add = ctx.server.add
        ctx.server.add = lambda name, req, rep, handler, *rest, **kw: add(name, req, rep, faults.wrap(name, handler), *rest, **kw)
        registered_build("sim")(ctx)

    return build


class EventLog:
    """The coordinator's events as they arrive."""

    def __init__(self) -> None:
        self.events: list[TaskEvent] = []
        self._cond = threading.Condition()
        self._decode = msgspec.json.Decoder(TaskEvent).decode

    def on_sample(self, sample: Any) -> None:
        with self._cond:
            self.events.append(self._decode(sample.payload.to_bytes()))
            self._cond.notify_all()

    def of(self, task_id: str) -> list[TaskEvent]:
        with self._cond:
            return [e for e in self.events if e.task_id == task_id]

    def wait_for(self, match: Callable[[TaskEvent], bool], timeout: float = 30.0) -> TaskEvent:
        """The first event matching, waiting up to `timeout` for it."""

        def first() -> TaskEvent | None:
            return next((e for e in self.events if match(e)), None)

        with self._cond:
            event = self._cond.wait_for(first, timeout)
        assert event is not None, "no matching coordinator event arrived"
        return event


@dataclass
class System:
    """A running system for the tests."""

    endpoint: str
    client: Client
    events: EventLog
    faults: SimFaults


@contextlib.contextmanager
def running_system(sim_options: dict[str, str]) -> Iterator[System]:
    """Every service on a fresh router, the sim with `sim_options` and registered through its own faults."""
    faults = SimFaults()
    with running_router() as endpoint, contextlib.ExitStack() as stack:
        for name, build, options in [("kb", registered_build("kb"), {}), ("planner", registered_build("planner"), {}),
                                     ("grounding-grasp", registered_build("grounding-grasp"), {}),
                                     ("grounding-scan", registered_build("grounding-scan"), {}),
                                     ("sim", faulty_sim(faults), sim_options),
                                     ("coordinator", coordinator, {})]:
            stack.enter_context(running_service(name, build, endpoint, options))
        client = stack.enter_context(rpc_client(endpoint))
        log = EventLog()
        subscriber = client.session.declare_subscriber(topic_key("coordinator", "events"), log.on_sample)
        stack.callback(subscriber.undeclare)
        yield System(endpoint, client, log, faults)


@pytest.fixture(scope="module")
def system() -> Iterator[System]:
    with running_system({}) as running:
        yield running


@pytest.fixture(scope="module")
def paced() -> Iterator[System]:
    """The system with its simulator driving at PACE, so a move can be caught, and stopped, half way."""
    with running_system({"pace": str(PACE)}) as running:
        yield running


@pytest.fixture
def faults(system: System) -> Iterator[SimFaults]:
    """The sim's faults, cleared after the test whatever happens."""
    yield system.faults
    system.faults.failing_grasps = 0
