"""How a task calls the other services: through the monitoring gate, abandoned at once on pre-emption
(the reply thread finishes on its own), and logged as a step of the task's journal. Around each simulator call
the task's SimWatch looks for a restart of the simulator; one seen interrupts the run (the task takes it up
again, or fails, as the world it finds allows). A fleet robot's grasp groundings go through its reservations, and
where its drives (or localisations) leave it is told to the KB for the others'."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any, TypeVar

import msgspec

from services.coordinator.journal import Journal
from services.coordinator.monitoring import Monitor
from services.coordinator.reservations import Reservations
from services.coordinator.statemachine import Context
from services.coordinator.world_watch import SimWatch
from shared.messages.grounding import GraspReply, GraspRequest
from shared.messages.sim import LocaliseReply, NavigateReply
from shared.rpc import Client, RpcError

T = TypeVar("T")
TIMEOUT_S = {"planner": 30.0, "kb": 10.0, "grounding-grasp": 30.0, "grounding-scan": 30.0, "sim": 60.0}


class Preempted(Exception):
    """The calling state was preempted before or during its call."""


class Link:
    """A task's line to the services: one client, its monitor and its journal."""

    def __init__(self, client: Client, monitor: Monitor, journal: Journal, world: SimWatch | None = None) -> None:
        self.client = client
        self.monitor = monitor
        self.journal = journal
        self.world = world or SimWatch(client)
        self.reservations = Reservations(client, self.robot) if self.robot else None
        """A fleet robot's: its grasp groundings keep out of the regions the others reserved, and reserve theirs."""
        self.idle: Callable[[], bool] = lambda: True
        """Whether no other task waits for the robot (the scheduler's queue is empty): a fleet robot then parks."""

    @property
    def robot(self) -> str:
        """The fleet robot this coordinator drives (its sim is sim/<robot>); "" for the home's one robot."""
        return self.client.aliases.get("sim", "sim").partition("/")[2]

    def call(self, ctx: Context, service: str, method: str, request: msgspec.Struct, reply_type: type[T], detail: str) -> T:
        """Call `service.method` for state `ctx.path`; raise Preempted if stopped (or the simulator restarted
        under the task), RpcError if the call failed."""
        if not self.monitor.gate(ctx):
            raise Preempted(ctx.path)
        sim = service == "sim"
        if sim and method != "reset":
            self._check_world(ctx)
        try:
            reply: Any
            if self.reservations is not None and (service, method) == ("grounding-grasp", "ground"):
                assert isinstance(request, GraspRequest)
                reply = self.reservations.ground(request, lambda req: _preemptible_call(self.client, ctx, service, method, req, GraspReply))
            else:
                reply = _preemptible_call(self.client, ctx, service, method, request, reply_type)
        except RpcError as exc:
            self.journal.step(ctx.path, f"{service}.{method}", detail, exc.message, None)
            if sim:
                self._check_world(ctx)
            raise
        self.journal.step(ctx.path, f"{service}.{method}", detail, "", reply)
        if self.reservations is not None and sim and isinstance(reply, NavigateReply | LocaliseReply):
            self.reservations.stands(reply.pose.x, reply.pose.y)
        if sim:
            self.world.learn()
            self._check_world(ctx)
        return reply

    def _check_world(self, ctx: Context) -> None:
        """Interrupt the run (raise Preempted) if the simulator restarted under the task, logging why as a step."""
        if why := self.world.restarted():
            self.journal.step(ctx.path, "sim.state", "check the simulator", why, None)
            self.monitor.interrupt(why)
            raise Preempted(ctx.path)


def _preemptible_call(client: Client, ctx: Context, service: str, method: str, request: msgspec.Struct,
                      reply_type: type[T]) -> T:
    """Make the call on a helper thread and wait for its reply or for the state's pre-emption."""
    done = threading.Event()
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["reply"] = client.call(service, method, request, reply_type, TIMEOUT_S[service])
        except RpcError as exc:
            box["error"] = exc
        finally:
            done.set()

    threading.Thread(target=work, name=f"call {service}.{method}", daemon=True).start()
    with ctx.on_preempt(done.set):
        done.wait()
    if ctx.preempt_requested:
        raise Preempted(ctx.path)
    if "error" in box:
        raise box["error"]
    return box["reply"]
