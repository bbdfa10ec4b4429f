"""`srs bench sim`: grasp check and path planning latency in the IPA kitchen, the wall time of a whole grasp
motion (planned, checked and run with physics), and the ratio of simulated to wall time of a full
navigate-detect-grasp-deliver sequence (experiment 1)."""

from __future__ import annotations

import math
import time

import numpy as np
import shapely

from services.sim.frs import load_sim_profile
from services.sim.grasping import GRASP_TYPES, GraspSolver
from services.sim.simulation import Simulation
from shared.bench import percentiles
from shared.environment import load_scenario
from shared.geometry import Point2, Pose2D
from shared.messages import sim as m

OBJECT = (-2.95, 0.2)
SEARCH_POSE = Pose2D(-2.3, 0.159, 0.0)
ALTITUDE = 0.95


def ring_band() -> tuple[float, float]:
    """Inner and outer radius of the sim profile's support band at the milk's altitude."""
    layer = load_sim_profile().layer_at(ALTITUDE)
    return layer.r_c - layer.support, layer.r_c + layer.support


def exp1_region(band: tuple[float, float]) -> list[Point2]:
    """A base region for experiment 1: the ring band shrunk by the sensor errors, on the free side (x > -2.3)."""
    e = 0.025
    ring = shapely.Point(*OBJECT).buffer(band[1] - e).difference(shapely.Point(*OBJECT).buffer(band[0] + e))
    region = ring.intersection(shapely.box(-2.3, -0.2, 0.0, 0.6))
    return Point2.of(region.exterior.coords)


def grasp_latency(sim: Simulation, samples: int, band: tuple[float, float], rng: np.random.Generator) -> list[float]:
    """Wall time of single IK-plus-collision checks from random poses near the ring."""
    assert sim.world is not None
    robot = sim.world.robot
    solver = GraspSolver(robot, sim.world.names)
    target = sim.world.objects["MilkBox0"]
    pos = sim.world.object_position("MilkBox0")
    times = []
    for k in range(samples):
        d, a = rng.uniform(*band), rng.uniform(-0.3, 0.3)
        x, y = OBJECT[0] + d * math.cos(a), OBJECT[1] + d * math.sin(a)
        robot.set_base(Pose2D(x, y, math.degrees(a)))
        t = time.perf_counter()
        solver.check(GRASP_TYPES[k % 4], (pos.x, pos.y, pos.z), target)
        times.append(time.perf_counter() - t)
    return times


def planning_latency(sim: Simulation, samples: int, rng: np.random.Generator) -> list[float]:
    """Wall time of A* plans between random free locations of the kitchen."""
    nav = sim.nav
    assert nav is not None
    lo_x, lo_y, hi_x, hi_y = nav.bounds.bounds
    free: list[tuple[float, float]] = []
    while len(free) < 2 * samples:
        x, y = rng.uniform(lo_x, hi_x), rng.uniform(lo_y, hi_y)
        if nav.blocker(x, y) is None:
            free.append((x, y))
    times = []
    for a, b in zip(free[::2], free[1::2]):
        t = time.perf_counter()
        nav.to_pose(a, b)
        times.append(time.perf_counter() - t)
    return times


def sequence(sim: Simulation, band: tuple[float, float]) -> tuple[float, float, float]:
    """One full experiment-1 fetch: (simulated seconds, wall seconds, wall seconds of the grasp motion)."""
    t = time.perf_counter()
    sim.reset(m.ResetRequest("exp1"))
    sim.navigate(m.NavigateRequest(pose=SEARCH_POSE))
    sim.detect(m.DetectRequest("MilkBox0"))
    sim.navigate(m.NavigateRequest(region=m.RegionGoal(exp1_region(band), face=OBJECT)))
    g = time.perf_counter()
    sim.grasp(m.GraspRequest("MilkBox0"))
    grasp_s = time.perf_counter() - g
    sim.put_on_tray()
    assert sim.world is not None
    order = sim.world.env.place("order")
    sim.navigate(m.NavigateRequest(pose=Pose2D(order.x + 0.5, order.y, 180.0)))
    sim.deliver(m.DeliverRequest("order"))
    return sim.sim_time, time.perf_counter() - t, grasp_s


def run(samples: int, runs: int) -> dict:
    """All figures of the benchmark."""
    rng = np.random.default_rng(7)
    band = ring_band()
    sim = Simulation()
    try:
        sim.reset(m.ResetRequest(inline=load_scenario("exp1")))
        grasp = percentiles(grasp_latency(sim, samples, band, rng))
        plan = percentiles(planning_latency(sim, samples, rng))
        seqs = [sequence(sim, band) for _ in range(runs)]
    finally:
        sim.close()
    sim_s = float(np.mean([s for s, _, _ in seqs]))
    wall_s = float(np.mean([w for _, w, _ in seqs]))
    return {
        "grasp_check": grasp,
        "grasp_motion": percentiles([g for _, _, g in seqs]),
        "path_planning": plan,
        "sequence_sim_s": sim_s,
        "sequence_wall_s": wall_s,
        "sim_over_wall": sim_s / wall_s,
        "targets": {"grasp_check_ms": 20.0, "path_planning_ms": 50.0, "sim_over_wall": 10.0},
    }
