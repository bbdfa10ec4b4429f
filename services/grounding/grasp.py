"""The grasp grounding block's core: optimal base pose, optimal base region and the reach re-check."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from services.grounding.clutter import openings
from services.grounding.cutsets import CutSets
from services.grounding.errors import NoCollisionFreePose
from services.grounding.frs import reachability
from services.grounding.obstacles import Obstacles
from services.grounding.optimum import OptimalPose, optimal_pose
from services.grounding.region import Region, optimal_region, reach_of_margin
from shared.geometry import Box, Point3D, Pose2D
from shared.messages.grounding import GRASP_TYPES
from shared.profile import RobotProfile


@dataclass(frozen=True)
class GraspGrounding:
    """ground(near, base_region(grasp(Obj))): the FRS layer used, p* and R*, and the grasp types the ring and
    the region were built from (all four without clutter)."""

    layer: str
    pose: OptimalPose
    region: Region
    open_types: list[str]


@dataclass(frozen=True)
class ReachCheck:
    """R of the current pose against the detected object's FRS, and the threshold of eq. 4.4."""

    reach: float
    threshold: float
    grasp_here: bool
    layer: str


def ground_grasp(obj: Point3D, robot: Pose2D, obstacles: Obstacles, profile: RobotProfile, e: float,
                 clutter: Sequence[Box] = ()) -> GraspGrounding:
    """Ground a grasp of the object at `obj` among `obstacles`, error budget e = e_nav + e_obj. Objects of
    `clutter` on the same surface close the grasp types whose approach they block (clutter.py): the ring is
    that of the types left open and the bearings where none is open are left out (docs/clutter.md); with no
    clutter this is the thesis's construction."""
    layer = profile.layer_at(obj.z)
    closed = None
    open_types: list[str] = list(GRASP_TYPES)
    if clutter:
        gaps = openings(obj, clutter)
        open_types = gaps.types
        if not open_types:
            raise NoCollisionFreePose(f"clutter blocks every grasp type of the object at ({obj.x:g}, {obj.y:g}) from every side")
        layer = layer.for_types(open_types)
        closed = gaps.closed_sectors(obj.x, obj.y, 2 * (layer.r_c + 2 * layer.support))
    reach_of_margin(e, layer)
    cuts = CutSets(obj.x, obj.y, layer, obstacles, (robot.x, robot.y), closed)
    pose = optimal_pose(cuts, profile, (robot.x, robot.y))
    return GraspGrounding(layer.name, pose, optimal_region(cuts, pose.c, e), open_types)


def reach_check(pose: Pose2D, obj: Point3D, profile: RobotProfile, e: float, open_types: Sequence[str] = GRASP_TYPES) -> ReachCheck:
    """Grasp from `pose` when R(pose) > (e_nav + e_obj) / s (thesis eq. 4.4), R that of the ring of the open
    grasp types (the HDZ-g's with all four)."""
    layer = profile.layer_at(obj.z).for_types(list(open_types))
    reach = reachability(pose.x, pose.y, pose.yaw, obj.x, obj.y, layer, profile)
    threshold = e / layer.support
    return ReachCheck(reach, threshold, reach > threshold, layer.name)
