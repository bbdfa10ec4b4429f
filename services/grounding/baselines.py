"""Base-pose baselines the fuzzy grounding is compared with (`srs bench fetch`): the original SRS code's circle
search, a naive stand-off from the supporting piece, and a sampling placer in the style of Reuleaux and
OpenRAVE's inverse reachability. Each gives one exact pose; none gives a region."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from services.grounding.errors import NoCollisionFreePose
from services.grounding.frs import working_heading
from services.grounding.obstacles import Obstacles
from services.grounding.scan import map_area, rejection
from shared.geometry import Box, Point3D, Pose2D, Wall, wrap_deg
from shared.profile import RobotProfile

SRS_RADII = (0.75, 0.8)
"""The original code's circle around the object and its fallback (m)."""
SRS_CLEARANCE = 0.6
"""Its crisp inflation of every obstacle (m): the base centre keeps this far from them."""
SRS_STEP_DEG = 5.0
"""Its angular step between candidates on the circle."""
NAIVE_STANDOFF = 0.8
"""How far out from the supporting piece's nearest edge the naive method stands (m)."""
SAMPLED_RADII = (0.4, 1.2)
"""The annulus the sampling placer draws base positions from: beyond the base's own footprint, within the arm's length."""
VERIFY_TRIES = 10
DEPTH_TIE = 1e-3


def srs_pose(obj: Point3D, robot: Pose2D, obstacles: Obstacles, walls: list[Wall], profile: RobotProfile) -> Pose2D:
    """The original SRS code's choice: on the 0.75 m circle (else the 0.8 m one) around the object, the first
    candidate counter-clockwise from the robot's bearing whose base centre keeps 0.6 m from every obstacle
    and lies on the map; NoCollisionFreePose if none does."""
    floor = map_area(walls)
    start = math.degrees(math.atan2(robot.y - obj.y, robot.x - obj.x))
    for radius in SRS_RADII:
        for k in range(round(360.0 / SRS_STEP_DEG)):
            a = math.radians(start + k * SRS_STEP_DEG)
            x, y = obj.x + radius * math.cos(a), obj.y + radius * math.sin(a)
            pose = Pose2D(x, y, working_heading(x, y, obj.x, obj.y, profile))
            if rejection(pose, obstacles, floor, SRS_CLEARANCE) is None:
                return pose
    raise NoCollisionFreePose(f"no pose {' or '.join(f'{r:g}' for r in SRS_RADII)} m around the object keeps {SRS_CLEARANCE:g} m from every obstacle")


def naive_pose(obj: Point3D, parent: Box, profile: RobotProfile) -> Pose2D:
    """Stand NAIVE_STANDOFF out from the edge of the supporting piece nearest the object, square to that edge,
    facing away from the piece (its working direction on it)."""
    c, s = math.cos(math.radians(parent.yaw)), math.sin(math.radians(parent.yaw))
    u = c * (obj.x - parent.x) + s * (obj.y - parent.y)
    v = -s * (obj.x - parent.x) + c * (obj.y - parent.y)
    hl, hw = parent.l / 2.0, parent.w / 2.0
    sides = [  # (depth of the object inside that edge, outward normal in the piece's frame, stand point there)
        (hl - u, 0.0, (hl + NAIVE_STANDOFF, v)),
        (hw + v, -90.0, (u, -hw - NAIVE_STANDOFF)),
        (hl + u, 180.0, (-hl - NAIVE_STANDOFF, v)),
        (hw - v, 90.0, (u, hw + NAIVE_STANDOFF)),
    ]
    _, normal, (pu, pv) = min(sides, key=lambda side: side[0])
    heading = wrap_deg(parent.yaw + normal + 180.0 + profile.working_direction_deg)
    return Pose2D(parent.x + c * pu - s * pv, parent.y + s * pu + c * pv, heading)


def sampled_pose(obj: Point3D, robot: Pose2D, score: Callable[[Sequence[Pose2D]], np.ndarray], rng: np.random.Generator, samples: int,
                 profile: RobotProfile, verify: Callable[[Pose2D], bool] | None = None) -> Pose2D:
    """The sampling placer: `samples` base positions uniform in the SAMPLED_RADII annulus around the object,
    each facing it with the working direction and scored by `score`, all in one call (how many grasp types work
    from each, 0 when the base collides); rank by best score, then by distance from any worse-scored sample (the most
    robust: within DEPTH_TIE of the farthest), then nearest to the robot; the first of the VERIFY_TRIES best that `verify` passes
    (the whole physical check, too slow for every sample; default: the best). NoCollisionFreePose if every
    sample scores 0 or none of those verify."""
    lo, hi = SAMPLED_RADII
    r = np.sqrt(rng.uniform(lo * lo, hi * hi, samples))
    a = rng.uniform(0.0, 2.0 * math.pi, samples)
    xs, ys = obj.x + r * np.cos(a), obj.y + r * np.sin(a)
    poses = [Pose2D(float(x), float(y), working_heading(float(x), float(y), obj.x, obj.y, profile)) for x, y in zip(xs, ys, strict=True)]
    scores = np.asarray(score(poses))
    if int(scores.max()) == 0:
        raise NoCollisionFreePose(f"none of {samples} sampled base poses reaches the object")
    ranked = []
    for level in sorted({int(s) for s in scores if s > 0}, reverse=True):
        top, worse = np.flatnonzero(scores == level), np.flatnonzero(scores < level)
        depth = np.full(top.size, math.inf)
        if worse.size:
            depth = np.hypot(xs[top, None] - xs[None, worse], ys[top, None] - ys[None, worse]).min(axis=1)
        near = np.hypot(xs[top] - robot.x, ys[top] - robot.y)
        robust = depth >= depth.max() - DEPTH_TIE
        ranked += [int(top[k]) for k in sorted(range(top.size), key=lambda k: (not robust[k], 0.0 if robust[k] else -depth[k], near[k]))]
    for i in ranked[:VERIFY_TRIES if verify is not None else 1]:
        if verify is None or verify(poses[i]):
            return poses[i]
    raise NoCollisionFreePose(f"none of the {VERIFY_TRIES} best of {samples} sampled base poses passes the whole grasp check")
