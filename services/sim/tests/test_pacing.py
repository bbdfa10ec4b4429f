"""Paced navigation: the base drives its path over wall time, `stop` interrupts it where it got to, and only
one drive runs at a time."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator

import pytest

from services.sim.bench import SEARCH_POSE
from services.sim.errors import SimFailure
from services.sim.simulation import Simulation
from shared.geometry import Point2, Pose2D
from shared.messages import sim as m

PACE = 5.0
ORIGIN = (0.0, 0.0)


@pytest.fixture(scope="module")
def paced() -> Iterator[Simulation]:
    s = Simulation(pace=PACE)
    yield s
    s.close()


class Drive:
    """A navigate running on its own thread, as a service worker runs it."""

    def __init__(self, sim: Simulation, req: m.NavigateRequest) -> None:
        self.reply: m.NavigateReply | None = None
        self.error: SimFailure | None = None
        self._thread = threading.Thread(target=self._run, args=(sim, req), daemon=True)
        self._thread.start()

    def _run(self, sim: Simulation, req: m.NavigateRequest) -> None:
        try:
            self.reply = sim.navigate(req)
        except SimFailure as exc:
            self.error = exc

    def join(self) -> m.NavigateReply:
        self._thread.join(30.0)
        assert self.reply is not None, self.error
        return self.reply


def moved_away(sim: Simulation, at_least: float, timeout: float = 20.0) -> Pose2D:
    """The true pose once the base is `at_least` metres from the origin (the state is served mid-drive)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pose = sim.state().pose
        if math.dist((pose.x, pose.y), ORIGIN) >= at_least:
            return pose
        time.sleep(0.02)
    raise AssertionError(f"the base did not move {at_least} m within {timeout} s")


def test_stop_leaves_the_base_part_way_and_the_drive_replies_stopped(paced: Simulation) -> None:
    paced.reset(m.ResetRequest("exp1"))
    drive = Drive(paced, m.NavigateRequest(pose=SEARCH_POSE))
    moved_away(paced, 0.2)
    with pytest.raises(SimFailure) as busy:
        paced.navigate(m.NavigateRequest(pose=Pose2D(0.5, 0.0, 0.0)))
    assert busy.value.code == "unavailable"
    t0 = time.monotonic()
    stop = paced.stop()
    assert time.monotonic() - t0 < 1.0
    reply = drive.join()
    assert stop.stopped and reply.outcome == "stopped"
    here = paced.state().pose
    assert reply.pose == here == stop.pose
    goal = (SEARCH_POSE.x, SEARCH_POSE.y)
    assert math.dist((here.x, here.y), ORIGIN) > 0.2 and math.dist((here.x, here.y), goal) > 0.2
    assert (reply.path[-1].x, reply.path[-1].y) == pytest.approx((here.x, here.y))
    assert 0.2 < reply.length < math.dist(ORIGIN, goal)
    full = paced.time.travel(math.dist(ORIGIN, goal), SEARCH_POSE.yaw, True)
    assert paced.time.startup_s < reply.duration_s < full and reply.sim_time == pytest.approx(reply.duration_s)
    time.sleep(0.2)
    assert paced.state().pose == here


def test_after_a_stop_the_next_drive_arrives(paced: Simulation) -> None:
    paced.reset(m.ResetRequest("exp1"))
    idle = paced.stop()
    assert not idle.stopped and idle.pose == Pose2D(0.0, 0.0, 0.0)
    ahead = m.RegionGoal(Point2.of([(0.3, -0.1), (0.5, -0.1), (0.5, 0.1), (0.3, 0.1)]), yaw=0.0)
    t0 = time.monotonic()
    reply = paced.navigate(m.NavigateRequest(region=ahead))
    wall = time.monotonic() - t0
    assert reply.outcome == "arrived" and 0.3 <= reply.pose.x <= 0.31 and reply.length == pytest.approx(0.3, abs=0.01)
    assert wall >= 0.8 * reply.duration_s / PACE  # driven over wall time, not at once
    assert reply.sim_time == pytest.approx(reply.duration_s)


def test_reset_stops_a_drive_in_progress(paced: Simulation) -> None:
    paced.reset(m.ResetRequest("exp1"))
    drive = Drive(paced, m.NavigateRequest(pose=SEARCH_POSE))
    moved_away(paced, 0.05)
    paced.reset(m.ResetRequest("exp1"))
    assert drive.join().outcome == "stopped"
    state = paced.state()
    assert state.pose == Pose2D(0.0, 0.0, 0.0) and state.sim_time == 0.0


def test_without_a_pace_navigation_is_at_once_and_stop_finds_nothing() -> None:
    sim = Simulation()
    try:
        sim.reset(m.ResetRequest("exp1"))
        reply = sim.navigate(m.NavigateRequest(pose=SEARCH_POSE))
        assert reply.outcome == "arrived" and not sim.stop().stopped
    finally:
        sim.close()
    with pytest.raises(ValueError, match="pace"):
        Simulation(pace=-1.0)
