"""The simulator's viewer channels (srs/v1/sim/viz/...), Foxglove-typed and logged on the simulator's timeline
(Simulation.clock_ns): the home and the robot's body at each reset, the frames and the base pose at every moment
of a motion (10 Hz of sim time) and after every action, the objects and the person, the planned path and the
driven trajectory. See scene.py for what each shows."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import msgspec

from services.sim import scene
from services.sim.simulation import Simulation
from services.sim.world import World
from shared.geometry import Point2, Pose2D
from shared.messages import foxglove as fg
from shared.messages import sim as m

VIZ = "viz"
CHANNELS: dict[str, type] = {"home": fg.SceneUpdate, "robot": fg.SceneUpdate, "things": fg.SceneUpdate, "tf": fg.FrameTransforms,
                             "pose": fg.PoseInFrame, "path": fg.PosesInFrame, "trajectory": fg.PosesInFrame}
"""Every viewer channel (viz/<name>) and its Foxglove type, declared by the service before it publishes."""
TRAJECTORY_EVERY = 10
"""Moments of a motion between two publications of the (growing) driven trajectory."""


def viz_topic(name: str) -> str:
    """The topic of one viewer channel (a fleet's sims are sim/<robot>, so their keys are the robot's already)."""
    return f"{VIZ}/{name}"


class SimViz:
    """Publishes what the simulation shows, through `publish(topic, message, log_ns)`."""

    def __init__(self, sim: Simulation, publish: Callable[[str, msgspec.Struct, int], None], robot: str = "") -> None:
        self.sim = sim
        self.robot = robot
        self._publish = publish
        self._view: scene.RobotView | None = None
        self._trajectory: list[Pose2D] = []
        self._moments = 0
        sim.watch = self.moment

    def send(self, name: str, message: msgspec.Struct, log_ns: int) -> None:
        self._publish(viz_topic(name), message, log_ns)

    def _human(self, sim_time: float) -> tuple[float, float, float] | None:
        h = self.sim.human
        return (*h.position(sim_time), h.radius) if h is not None else None

    def moment(self, sim_time: float, arm: bool) -> None:
        """A moment of a motion (called under the action lock): frames (the links only if the arm moved), pose, and
        what is carried or walks; every few moments the trajectory so far."""
        world, t = self.sim.world, self.sim.clock_ns(sim_time)
        assert world is not None
        self.send("tf", self._seen(world).frames(t, links=arm), t)
        pose = world.robot.base_pose()
        self.send("pose", scene.base_pose(pose, t), t)
        if self.sim.holding is not None or self.sim.human is not None:
            self.send("things", scene.things(world, self._sizes(), t, self._human(sim_time)), t)
        if not arm:
            self._trajectory.append(pose)
            self._moments += 1
            if self._moments % TRAJECTORY_EVERY == 0:
                self.send("trajectory", scene.poses(self._trajectory, t), t)

    def _seen(self, world: World) -> scene.RobotView:
        """The robot's view of the world, made on first use when another robot of a shared world loaded it."""
        if self._view is None:
            self._view = scene.RobotView(world, self.robot)
        return self._view

    def _sizes(self) -> dict[str, tuple[float, float, float]]:
        return {name: (o.l, o.w, o.h) for name, o in self.sim.truth.items()}

    def after(self, request: Any, reply: Any) -> None:
        """After an action: a reset draws the home and the robot anew; a navigation its path; every action the
        frames, pose and things as they are now."""
        with self.sim.lock:
            world = self.sim.world
            if world is None or self.sim.scenario is None:
                return
            now = self.sim.clock_ns()
            if isinstance(reply, m.ResetReply):
                self._view = scene.RobotView(world, self.robot)
                self._trajectory, self._moments = [], 0
                self.send("home", scene.home(world, now), now)
                self.send("robot", self._view.body(now), now)
                self.send("path", scene.poses([], now), now)
            view = self._seen(world)
            if isinstance(reply, m.NavigateReply):
                began = self.sim.clock_ns(reply.sim_time - reply.duration_s)
                self.send("path", scene.poses(scene.along(Point2.pairs(reply.path), reply.pose.yaw), began), began)
            pose = world.robot.base_pose()
            self._trajectory.append(pose)
            self.send("tf", view.frames(now), now)
            self.send("pose", scene.base_pose(pose, now), now)
            self.send("things", scene.things(world, self._sizes(), now, self._human(self.sim.sim_time)), now)
            self.send("trajectory", scene.poses(self._trajectory, now), now)
