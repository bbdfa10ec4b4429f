"""The simulator as a service "sim": each core action is an RPC method (`state` reads the world state), and the
world state is published on srs/v1/sim/world after every action, the viewer channels on srs/v1/sim/viz/... (viz.py), all on the sim's timeline.
Options: gui=1 opens a PyBullet window, scenario=NAME resets at start, pace=F drives navigation over wall time at real-time factor F (0, the default: at once) so `stop` can interrupt it.
While nobody coordinates the base it does not drive: when the coordinator's liveliness token goes (it died), a drive under way stops.

Served for several robots by one process (`srs serve sim --robots r1,r2`), every robot is sim/<robot> with its
own keys, methods and world stream, and their bodies share one world (fleet.py): each robot's navigation keeps
clear of the others, and each world state lists every robot's body."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import msgspec
import zenoh

from services.sim.estimate import estimate
from services.sim.fleet import Fleet
from services.sim.simulation import Simulation
from services.sim.viz import CHANNELS, SimViz, viz_topic
from shared.keys import WORLD_TOPIC, alive_key
from shared.messages import sim as m
from shared.rpc import DEFAULT_REQUEST_BYTES, MAX_REQUEST_BYTES
from shared.service import ServiceContext


class SimOptions(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """What `--option` may set on the sim service."""

    gui: bool = False
    """Open a PyBullet window (gui=1)."""
    pace: float = 0.0
    """Simulated seconds per wall second while navigating; 0: as fast as possible."""
    scenario: str = ""
    """A shipped scenario to reset to at start."""


def build(ctx: ServiceContext) -> None:
    """Create the simulation and register its methods."""
    options = ctx.typed_options(SimOptions)
    robot = ctx.name.partition("/")[2]
    fleet: Fleet | None = None
    if ctx.robots:  # one world for every robot this process serves: the first robot's build makes it
        if "fleet" not in ctx.shared:
            ctx.shared["fleet"] = Fleet(ctx.robots, gui=options.gui, pace=options.pace)
            ctx.on_close(ctx.shared["fleet"].close)  # the first built is the last closed
        fleet = ctx.shared["fleet"]
        sim = fleet.bodies[robot].sim
    else:
        sim = Simulation(gui=options.gui, pace=options.pace)
        ctx.on_close(sim.close)
    ctx.declare_topic(WORLD_TOPIC, m.SimState)
    for channel, message_type in CHANNELS.items():
        ctx.declare_topic(viz_topic(channel), message_type)
    viz = SimViz(sim, ctx.publish, robot)  # sim/<robot> in a fleet: frames <robot>/base_link
    stop_when_unattended(ctx, sim, f"coordinator/{robot}" if robot else "coordinator")

    reset: Callable[[m.ResetRequest], m.ResetReply] = sim.reset if fleet is None else functools.partial(fleet.reset_one, robot)

    def world_state() -> m.SimState:
        """The world state, with every robot's body in a fleet's world."""
        if fleet is None:
            return sim.state()
        with sim.lock:
            poses = fleet.poses()
            return msgspec.structs.replace(sim.state(), robots=[m.RobotPose(n, p) for n, p in poses.items()],
                                           closest_robot=fleet.closest if math.isfinite(fleet.closest) else None)

    if fleet is not None:
        fleet.live(robot)  # its viewer made: the watcher notes the gaps between the bodies too
    if options.scenario:  # before any method is served: a call must not meet the world loaded but not yet drawn
        request = m.ResetRequest(options.scenario)
        viz.after(request, reset(request))

    def serve(method: str, request_type: type, reply_type: type, action: Callable[[Any], Any], idempotent: bool = True,
              max_bytes: int = DEFAULT_REQUEST_BYTES) -> None:
        """Register one method (a SimFailure is answered with its code); the world state is published after success.
        Idempotent unless said otherwise: resets, reads and moves to an absolute goal do the same done twice."""

        def handler(req: Any) -> Any:
            reply = action(req)
            state = world_state()
            ctx.publish(WORLD_TOPIC, state, state.clock_ns)
            viz.after(req, reply)
            return reply

        ctx.server.add(method, request_type, reply_type, handler, idempotent, max_bytes=max_bytes)

    serve("reset", m.ResetRequest, m.ResetReply, reset, max_bytes=MAX_REQUEST_BYTES)  # an inline scenario
    serve("localise", m.LocaliseRequest, m.LocaliseReply, lambda _: sim.localise())
    serve("navigate", m.NavigateRequest, m.NavigateReply, sim.navigate)
    serve("stop", m.StopRequest, m.StopReply, lambda _: sim.stop())
    serve("estimate", m.EstimateRequest, m.EstimateReply, lambda req: estimate(sim, req))
    serve("detect", m.DetectRequest, m.DetectReply, sim.detect)
    serve("grasp", m.GraspRequest, m.GraspReply, sim.grasp, idempotent=False)  # moves an object: twice is not once
    serve("put_on_tray", m.PutOnTrayRequest, m.PutOnTrayReply, lambda _: sim.put_on_tray(), idempotent=False)
    serve("deliver", m.DeliverRequest, m.DeliverReply, sim.deliver, idempotent=False)
    serve("walk_human", m.HumanWalkRequest, m.HumanWalkReply, sim.walk_human, idempotent=False)
    serve("sense_human", m.SenseHumanRequest, m.HumanReply, lambda _: sim.sense_human())
    serve("state", m.StateRequest, m.SimState, lambda _: world_state())


def stop_when_unattended(ctx: ServiceContext, sim: Simulation, coordinator: str) -> None:
    """Stop the drive under way when `coordinator`'s liveliness token goes: a base nobody coordinates must not
    keep driving (the callback only sets the drive's stop flag, it never waits)."""

    def on_token(sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.DELETE:
            sim.halt()

    watch = ctx.session.liveliness().declare_subscriber(alive_key(coordinator), on_token)
    ctx.on_close(watch.undeclare)
