"""How a task calls the other services: through the monitoring gate, abandoned at once on pre-emption
(the reply thread finishes on its own), and logged as a step of the task's journal. Around each simulator call
the task's SimWatch looks for a restart of the simulator, and during it the simulator's liveliness token is
watched (its departure wakes the task's thread); a restart seen interrupts the run (the task takes it up
again, or fails, as the world it finds allows), and a cancel while it waits for the simulator's return is acted on
at once. When the same simulator is back (its link was lost, not its world), the call lost with the link is asked
again if it is idempotent (a drive once what is left of it is stopped). A fleet robot's grasp groundings go through its reservations, and
where its drives (or localisations) leave it is told to the KB for the others'."""

from __future__ import annotations

import contextlib
import functools
import logging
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
from shared.messages.sim import LocaliseReply, NavigateReply, StopReply, StopRequest
from shared.rpc import CallTimeout, Client, NoService, RpcError

T = TypeVar("T")
log = logging.getLogger(__name__)
TIMEOUT_S = {"planner": 30.0, "kb": 10.0, "grounding-grasp": 30.0, "grounding-scan": 30.0, "sim": 60.0}
STOP_TIMEOUT_S = 1.0
"""How long a stop of the base (a preempted move's, or a drive's lost with the link) waits for the simulator."""
ASK_AGAIN = 3
"""How often a call lost with the link to a simulator that is back (the same one) is asked again."""


class Preempted(Exception):
    """The calling state was preempted before or during its call."""


class Link:
    """A task's line to the services: one client, its monitor and its journal."""

    def __init__(self, client: Client, monitor: Monitor, journal: Journal, world: SimWatch, crowd_patience_s: float) -> None:
        self.client = client
        self.monitor = monitor
        self.journal = journal
        self.world = world
        self.reservations = Reservations(client, self.robot, crowd_patience_s) if self.robot else None
        """A fleet robot's: its grasp groundings keep out of the regions the others reserved (waiting up to
        `crowd_patience_s` for them to leave more than a compromise), and reserve theirs."""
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
        watched = sim and bool(self.world.boot)  # the task has a world there: a restart is the task's to handle, at once
        try:
            reply: Any
            if self.reservations is not None and (service, method) == ("grounding-grasp", "ground"):
                assert isinstance(request, GraspRequest)
                reply = self.reservations.ground(request, lambda req: _preemptible_call(self.client, ctx, service, method, req, GraspReply),
                                                 functools.partial(_pause, ctx),
                                                 lambda why: self.journal.step(ctx.path, "fleet.wait", why, "", None))
            elif watched:
                reply = _preemptible_call(self.client, ctx, service, method, request, reply_type, False,
                                          functools.partial(self._same_sim_back, ctx, method, detail))
            else:
                reply = _preemptible_call(self.client, ctx, service, method, request, reply_type)
        except RpcError as exc:
            self.journal.step(ctx.path, f"{service}.{method}", detail, exc.message, None)
            if sim:
                self._check_world(ctx, gone=watched and isinstance(exc, NoService | CallTimeout))
            raise
        self.journal.step(ctx.path, f"{service}.{method}", detail, "", reply)
        if self.reservations is not None and sim and isinstance(reply, NavigateReply | LocaliseReply):
            self.reservations.stands(reply.pose.x, reply.pose.y)
        if sim:
            self.world.learn()
            self._check_world(ctx)
        return reply

    def _same_sim_back(self, ctx: Context, method: str, detail: str) -> bool:
        """The simulator's token went (or a call to it found nobody) mid-call: Preempted if it restarted or does not
        come back; once the same simulator answers again (its link was lost, not its world), whether to ask again: the
        call in flight is lost with the link, so an idempotent one is asked again (a drive after stopping what is left
        of it: the simulator stops a drive whose coordinator it lost sight of, or may still be driving the old one)."""
        self._check_world(ctx, gone=True)
        if not self.client.idempotent("sim", method):
            return False  # done twice is not done once: wait for its own reply
        self.journal.step(ctx.path, f"sim.{method}", detail, "the link to the simulator was lost mid-call (the same "
                          "simulator is back): asked again", None)
        if method == "navigate":
            self.stop_base(ctx.path)
        return True

    def stop_base(self, path: str) -> None:
        """Ask the simulator to stop the base (where it is), logged as a step of state `path`."""
        try:
            reply = self.client.call("sim", "stop", StopRequest(), StopReply, STOP_TIMEOUT_S, retry=False)  # gone: no drive
        except RpcError as exc:
            log.warning("%s: could not stop the base: %s", path, exc)
            return
        self.journal.step(path, "sim.stop", "stop the base", "", reply)

    def _check_world(self, ctx: Context, gone: bool = False) -> None:
        """Interrupt the run (raise Preempted) if the simulator restarted under the task (or, `gone` mid-call, did
        not come back), logging why as a step. Waiting for a simulator that is coming back is given up at once when
        the state is preempted (a user's cancel)."""
        if why := _until_preempted(ctx, functools.partial(self.world.restarted, gone)):
            self.journal.step(ctx.path, "sim.state", "check the simulator", why, None)
            self.journal.interruption = f"{why} {self.journal.where()}"
            self.monitor.interrupt(why)
            raise Preempted(ctx.path)


def _pause(ctx: Context, seconds: float) -> None:
    """Wait `seconds` for the state `ctx`; Preempted if it is stopped meanwhile."""
    if ctx.wait(seconds):
        raise Preempted(ctx.path)


def _until_preempted(ctx: Context, fn: Callable[[], T]) -> T:
    """`fn()` on a helper thread, waited for until the state is preempted (then Preempted; the helper finishes on its
    own)."""
    done = threading.Event()
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # handed to the waiting thread
            box["error"] = exc
        finally:
            done.set()

    threading.Thread(target=work, name="preemptible", daemon=True).start()
    with ctx.on_preempt(done.set):
        done.wait()
    if ctx.preempt_requested:
        raise Preempted(ctx.path)
    if "error" in box:
        raise box["error"]
    return box["value"]


def _preemptible_call(client: Client, ctx: Context, service: str, method: str, request: msgspec.Struct,
                      reply_type: type[T], retry: bool = True, on_gone: Callable[[], bool] | None = None) -> T:
    """Make the call on a helper thread and wait for its reply or for the state's pre-emption; with `on_gone`, wake
    too when the service's token goes (or the call found nobody) and let `on_gone` judge: it raises to abandon the
    call, returns True to ask again (the call was lost with the link; up to ASK_AGAIN times) or False to wait on.
    `retry`: whether the client rides out a restart of the callee itself."""
    wake, departed = threading.Event(), threading.Event()

    def issue() -> dict[str, Any]:
        box: dict[str, Any] = {}

        def work() -> None:
            try:
                box["reply"] = client.call(service, method, request, reply_type, TIMEOUT_S[service], retry)
            except RpcError as exc:
                box["error"] = exc
            finally:
                wake.set()  # an attempt given up on wakes too: its box is no longer looked at

        threading.Thread(target=work, name=f"call {service}.{method}", daemon=True).start()
        return box

    def gone() -> None:
        departed.set()
        wake.set()

    box, asked = issue(), 1
    told = client.departures_told(service, gone) if on_gone is not None else contextlib.nullcontext()
    with ctx.on_preempt(wake.set), told:
        while not ctx.preempt_requested:
            wake.wait()
            wake.clear()
            if ctx.preempt_requested:
                break
            lost = on_gone is not None and isinstance(box.get("error"), NoService)
            if "reply" in box or ("error" in box and not lost):
                break
            if not (lost or departed.is_set()):
                continue  # an earlier attempt ended
            departed.clear()
            assert on_gone is not None
            if on_gone() and asked <= ASK_AGAIN:
                box, asked = issue(), asked + 1
            elif lost:
                break
    if ctx.preempt_requested:
        raise Preempted(ctx.path)
    if "error" in box:
        raise box["error"]
    return box["reply"]
