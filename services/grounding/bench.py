"""`srs bench grounding`: grasp-grounding latency in-process and over Zenoh, side by side with baselines.

Baselines, run in the same process on the same scenes: a dense-grid search of the same optimum
(C~ sampled on the plateau ring every GRID_STEP m, best value then nearest to the robot), the thesis's
construction of the same scene without its clutter and people (for the hard-world cases: one kitchen scene, and
every grounding of a hard-world fetch run stored in hard_scenes.json), and over Zenoh
the `reach` method, a round trip with almost no work, which isolates the transport cost.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable

import msgspec
import numpy as np

from services.grounding.answers import answer_grasp
from services.grounding.hard_scenes import attempt, bare, load_hard_scenes
from services.grounding.obstacles import Obstacles
from services.grounding.optimum import TIE
from services.grounding.scene import scenario_scene
from shared.bench import emit, percentiles, time_calls
from shared.geometry import Box, Cylinder, Point3D, Pose2D
from shared.messages.grounding import GraspReply, GraspRequest, Person, ReachReply, ReachRequest
from shared.profile import load_profile

GRID_STEP = 0.005
DENSITY_M2 = 2.0


def room(n: int, seed: int = 0) -> GraspRequest:
    """A square room holding n obstacles (boxes and cylinders, one per DENSITY_M2 m²), the object on a
    table at its centre and the robot in a corner."""
    rng = np.random.default_rng(seed)
    half = math.sqrt(n * DENSITY_M2) / 2
    table = Box("Table", 0.0, 0.0, 0.0, 0.8, 0.6, 0.8)
    boxes: list[Box] = [table]
    cylinders: list[Cylinder] = []
    while len(boxes) + len(cylinders) < n:
        x, y = (float(v) for v in rng.uniform(-half, half, 2))
        if math.hypot(x, y) < 0.9:
            continue
        if rng.random() < 0.7:
            l, w = (float(v) for v in rng.uniform(0.3, 1.0, 2))
            boxes.append(Box(f"B{len(boxes)}", x, y, float(rng.uniform(-180, 180)), l, w, 0.8))
        else:
            cylinders.append(Cylinder(x, y, float(rng.uniform(0.05, 0.3))))
    return GraspRequest(robot=Pose2D(-half + 0.5, -half + 0.5, 0.0), object=Point3D(0.1, 0.05, 0.95),
                        furniture=boxes, cylinders=cylinders)


def grid_optimum(req: GraspRequest) -> tuple[float, float, float]:
    """Baseline: (x, y, c*) by sampling the depth t(l) of optimum.py on a polar grid over the plateau ring
    (t = D below d_max, else d_max plus the clearance in F), best within TIE then nearest to the robot."""
    assert req.object is not None  # the scene is built with one
    layer = load_profile(req.profile).layer_at(req.object.z)
    obstacles = Obstacles(req.furniture, req.cylinders, req.walls)
    radii = np.arange(layer.r_in, layer.r_out + 1e-12, GRID_STEP)
    angles = np.arange(0.0, 2 * math.pi, GRID_STEP / layer.r_out)
    rr, aa = (a.ravel() for a in np.meshgrid(radii, angles))
    xs, ys = req.object.x + rr * np.cos(aa), req.object.y + rr * np.sin(aa)
    every = np.arange(len(obstacles))
    clear = obstacles.clearances(xs, ys, every) if len(obstacles) else np.full(len(xs), np.inf)
    inside = np.minimum(rr - layer.r_in, layer.r_out - rr)
    depth = np.where(clear < layer.r_in, clear, layer.r_in + np.minimum(inside, clear - layer.r_in))
    best = depth >= depth.max() - TIE
    i = int(np.argmin(np.where(best, np.hypot(xs - req.robot.x, ys - req.robot.y), np.inf)))
    return float(xs[i]), float(ys[i]), float(min(1.0, depth.max() / layer.r_in))


def _case(req: GraspRequest, n: int) -> dict:
    """Our latency, the grid baseline's, their ratio and how far apart their answers are."""
    ours = percentiles(time_calls(lambda: answer_grasp(req), n))
    grid = percentiles(time_calls(lambda: grid_optimum(req), max(5, n // 20)))
    reply = answer_grasp(req)
    gx, gy, gc = grid_optimum(req)
    return {
        "ours": ours,
        "grid_baseline": grid,
        "ratio_p50": ours["p50_ms"] / grid["p50_ms"],
        "c_star": reply.c_star,
        "grid_c_star": gc,
        "pose_gap_m": math.hypot(reply.pose.x - gx, reply.pose.y - gy),
        "obstacles": len(req.furniture) + len(req.cylinders) + len(req.walls),
    }


def cluttered(req: GraspRequest) -> GraspRequest:
    """The scene with the hard world's load (issue 15): five boxes and bottles within 0.25 m of the object on its
    surface, its footprint yaw known, a sim profile with per-type rings and two people walking nearby."""
    assert req.object is not None  # the scene is built with one
    o = req.object
    top = o.z - 0.1  # the milk box's supporting surface
    spots = [(0.2, 60.0, 0.12), (0.18, 150.0, 0.2), (0.22, 230.0, 0.22), (0.16, 300.0, 0.12), (0.24, 100.0, 0.2)]
    clutter = [Box(f"C{k}", o.x + r * math.cos(math.radians(a)), o.y + r * math.sin(math.radians(a)), 15.0 * k, 0.07, 0.07, top + h)
               for k, (r, a, h) in enumerate(spots)]
    people = [Person(o.x + 1.8, o.y - 1.2, -0.4, 0.1, 0.25, "P1"), Person(o.x - 1.5, o.y - 1.6, 0.3, -0.3, 0.25, "P2")]
    return msgspec.structs.replace(req, clutter=clutter, object_yaw=0.0, people=people, arrive_s=6.0, profile="sim")


def _hard_case(req: GraspRequest, n: int) -> dict:
    """Ours on the cluttered scene with people against the thesis's construction of the bare scene, call by call in
    turn (_side_by_side), wall and CPU time."""
    hard = cluttered(req)
    bare_scene = msgspec.structs.replace(req, profile="sim")
    wall, cpu, thesis_wall, thesis_cpu = (percentiles(t) for t in _side_by_side(lambda: answer_grasp(hard), lambda: answer_grasp(bare_scene), n))
    return {"ours": wall, "thesis_bare_scene": thesis_wall, "ratio_p50": wall["p50_ms"] / thesis_wall["p50_ms"],
            "ours_cpu": cpu, "thesis_bare_scene_cpu": thesis_cpu, "ratio_p50_cpu": cpu["p50_ms"] / thesis_cpu["p50_ms"],
            "open_types": answer_grasp(hard).open_types}


def _side_by_side(ours: Callable[[], object], thesis: Callable[[], object], rounds: int) -> tuple[list[float], ...]:
    """Wall and CPU seconds of `rounds` calls of each, alternating (after one untimed call of each), so that both see
    the same load on a shared machine: (ours wall, ours CPU, thesis wall, thesis CPU)."""
    ours(), thesis()
    out: tuple[list[float], ...] = ([], [], [], [])
    for _ in range(rounds):
        for call, wall, cpu in ((ours, out[0], out[1]), (thesis, out[2], out[3])):
            w, c = time.perf_counter(), time.process_time()
            call()
            wall.append(time.perf_counter() - w)
            cpu.append(time.process_time() - c)
    return out


def _hard_world(rounds: int) -> dict:
    """Ours on every stored grounding of the hard world (hard_scenes.py: clutter, grasp types that failed, people),
    each `rounds` times, against the thesis's construction of the same scenes bare, call by call in turn; wall time
    and the process's CPU time (what the grounding itself costs when other work shares the cores)."""
    scenes = load_hard_scenes()
    runs = [_side_by_side(functools.partial(attempt, s), functools.partial(attempt, bare(s)), rounds) for s in scenes]
    every = [[t for run in runs for t in run[k]] for k in range(4)]
    both = [t for s, run in zip(scenes, runs) if s.clutter and s.people for t in run[0]]
    figures = {"ours": percentiles(every[0]), "thesis_bare_scenes": percentiles(every[2]), "ours_clutter_and_people": percentiles(both),
               "ours_cpu": percentiles(every[1]), "thesis_bare_scenes_cpu": percentiles(every[3])}
    return {**figures, "ratio_p50": figures["ours"]["p50_ms"] / figures["thesis_bare_scenes"]["p50_ms"],
            "ratio_p50_cpu": figures["ours_cpu"]["p50_ms"] / figures["thesis_bare_scenes_cpu"]["p50_ms"], "scenes": len(scenes)}


def _over_zenoh(req: GraspRequest, n: int) -> dict:
    """ground and reach through a loopback router and the real grounding-grasp service."""
    from services.grounding.grasp_service import build
    from shared.testing import rpc_client, running_router, running_service

    assert req.object is not None  # the scene is built with one
    reach = ReachRequest(req.robot, req.object)
    with running_router() as endpoint, running_service("grounding-grasp", build, endpoint), \
            rpc_client(endpoint, caller="bench") as client:
        ground = percentiles(time_calls(lambda: client.call("grounding-grasp", "ground", req, GraspReply), n))
        trip = percentiles(time_calls(lambda: client.call("grounding-grasp", "reach", reach, ReachReply), n))
    return {"ground": ground, "reach_baseline": trip, "ratio_p50": ground["p50_ms"] / trip["p50_ms"]}


def run(samples: int, zenoh_samples: int) -> None:
    """Measure every case and emit the figures."""
    from rich.progress import track

    kitchen = {name: scenario_scene(name, "MilkBox0") for name in ("exp1", "exp2")}
    figures: dict = {}
    for name, req in track(list(kitchen.items()), description="kitchen in-process"):
        figures[f"kitchen_{name}"] = _case(req, samples)
    for n in track([10, 50, 200], description="rooms in-process"):
        figures[f"room_{n}"] = _case(room(n), samples)
    figures["kitchen_exp2_clutter_people"] = _hard_case(kitchen["exp2"], samples)
    figures["hard_world_scenes"] = _hard_world(max(1, samples // 20))
    figures["zenoh_kitchen_exp1"] = _over_zenoh(kitchen["exp1"], zenoh_samples)
    figures["targets_ms"] = {"kitchen_in_process_p50": 2.0, "kitchen_zenoh_p50": 5.0, "room_50_p50": 10.0, "kitchen_clutter_people_p50": 5.0,
                            "hard_world_scenes_p50": 5.0}
    emit("grounding", figures)
