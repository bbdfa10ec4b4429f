"""The grasp grounding block's core: optimal base pose, optimal base region and the reach re-check."""

from __future__ import annotations

from dataclasses import dataclass

from services.grounding.cutsets import CutSets
from services.grounding.frs import reachability
from services.grounding.obstacles import Obstacles
from services.grounding.optimum import OptimalPose, optimal_pose
from services.grounding.region import Region, optimal_region, reach_of_margin
from shared.geometry import Point3D, Pose2D
from shared.profile import RobotProfile


@dataclass(frozen=True)
class GraspGrounding:
    """ground(near, base_region(grasp(Obj))): the FRS layer used, p* and R*."""

    layer: str
    pose: OptimalPose
    region: Region


@dataclass(frozen=True)
class ReachCheck:
    """R of the current pose against the detected object's FRS, and the threshold of eq. 4.4."""

    reach: float
    threshold: float
    grasp_here: bool
    layer: str


def ground_grasp(obj: Point3D, robot: Pose2D, obstacles: Obstacles, profile: RobotProfile, e: float) -> GraspGrounding:
    """Ground a grasp of the object at `obj` among `obstacles`, error budget e = e_nav + e_obj."""
    layer = profile.layer_at(obj.z)
    reach_of_margin(e, layer)
    cuts = CutSets(obj.x, obj.y, layer, obstacles, (robot.x, robot.y))
    pose = optimal_pose(cuts, profile, (robot.x, robot.y))
    return GraspGrounding(layer.name, pose, optimal_region(cuts, pose.c, e))


def reach_check(pose: Pose2D, obj: Point3D, profile: RobotProfile, e: float) -> ReachCheck:
    """Grasp from `pose` when R(pose) > (e_nav + e_obj) / s (thesis eq. 4.4)."""
    layer = profile.layer_at(obj.z)
    reach = reachability(pose.x, pose.y, pose.yaw, obj.x, obj.y, layer, profile)
    threshold = e / layer.support
    return ReachCheck(reach, threshold, reach > threshold, layer.name)
