"""The grasp grounding block's core: optimal base pose, optimal base region and the reach re-check."""

from __future__ import annotations

import dataclasses
import heapq
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import shapely

from services.grounding.clutter import FailedFrom, Openings, openings
from services.grounding.cutsets import CutSets, RingNear
from services.grounding.errors import NoCollisionFreePose
from services.grounding.frs import reachability, working_heading
from services.grounding.obstacles import Obstacles
from services.grounding.optimum import OptimalPose, optimal_pose
from services.grounding.region import Region, optimal_region, reach_of_margin
from shared.geometry import Box, Point3D, Pose2D
from shared.messages.grounding import GRASP_TYPES
from shared.profile import Layer, RobotProfile


@dataclass(frozen=True)
class GraspGrounding:
    """ground(near, base_region(grasp(Obj))): the FRS layer used, p* and R*, and the grasp types the ring and
    the region were built from (all four, the HDZ-g, when nothing is known of the surface; else the one chosen)."""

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


def _ground_on(cuts: CutSets, robot: Pose2D, profile: RobotProfile, e: float, types: list[str]) -> GraspGrounding:
    """p* and R* on the ring of `cuts` (thesis Chs. 4 and 5), held to where the base fits (_where_the_base_fits)."""
    pose = optimal_pose(cuts, profile, (robot.x, robot.y))
    return GraspGrounding(cuts.layer.name, *_where_the_base_fits(cuts, pose, optimal_region(cuts, pose.c, e), profile), types)


FIT_MARGIN = 2e-3
"""How much more than the base's radius R*'s points are kept from the footprints when it is cut to where the base fits
(m): clear of rounding at the edge, which the simulator's navigation would take for a touch."""


def _where_the_base_fits(cuts: CutSets, pose: OptimalPose, region: Region, profile: RobotProfile) -> tuple[OptimalPose, Region]:
    """p* and R* where the base's footprint, a disc of the profile's base_radius (the one the simulator drives), is clear
    of the obstacles. The thesis's C_i is a point robot's: where the best clearance on the ring, c * d_max, is under the
    base's radius, R* is cut to its points that far from every footprint and p* moved to the nearest of them, so any
    pose of R* is one the base can stand at (R*'s description is the thesis's); when no point of R* is, both stay as
    the thesis gives them and the base cannot stand there (docs/clutter.md)."""
    if pose.c * cuts.d_max >= profile.base_radius:
        return pose, region
    fits = cuts.cut_inside(region.polygon, profile.base_radius + FIT_MARGIN)  # R* is small: footprints grown over its box only
    if fits.is_empty:
        return pose, region
    x, y = shapely.get_coordinates(shapely.shortest_line(fits, shapely.Point(pose.x, pose.y)))[0]
    moved = OptimalPose(float(x), float(y), working_heading(x, y, cuts.ox, cuts.oy, profile), pose.c_star,
                        cuts.obstacles.constraint(x, y, cuts.d_max))
    return moved, dataclasses.replace(region, polygon=fits)


def _rank(cuts: CutSets) -> float:
    """c* of a ring as sampled (CutSets.ring_clearance: within its gap of the exact value), 0 if no base location
    of the ring is on the robot's side of the walls or clutter leaves it no bearing."""
    if len(cuts.idx) == 0:
        return 0.0 if cuts.within(cuts.layer.r_in, cuts.layer.r_out).is_empty else 1.0
    best_seen, _, _ = cuts.ring_clearance
    return min(1.0, best_seen / cuts.d_max)


class _Rings:
    """The RingNear of each ring around the object, built when first asked for: grasp types with the same ring share
    one, and a type never reached in the order costs none."""

    def __init__(self, obj: Point3D, robot: Pose2D, obstacles: Obstacles) -> None:
        self.obj, self.robot, self.obstacles = obj, robot, obstacles
        self._made: dict[tuple[float, float, float], RingNear] = {}

    def of(self, ring: Layer) -> RingNear:
        """The RingNear of `ring`."""
        key = (ring.r_c, ring.plateau, ring.support)
        if key not in self._made:
            self._made[key] = RingNear(self.obj.x, self.obj.y, ring, self.obstacles, (self.robot.x, self.robot.y))
        return self._made[key]


@dataclass
class _Option:
    """An open grasp type with a ring thick enough for the errors: its ring, what that ring shares with the other
    types' (RingNear, from `rings`), and its own CutSets once built (the bearings closed to it cut out of the walls'
    domain)."""

    k: int
    grasp_type: str
    ring: Layer
    rings: _Rings
    cuts: CutSets | None = None

    @property
    def near(self) -> RingNear:
        """What its ring shares with the other types'."""
        return self.rings.of(self.ring)

    def cuts_among(self, obj: Point3D, robot: Pose2D, gaps: Openings) -> CutSets:
        """Its CutSets, built on first use: the closed wedges and the domain less them are the costly part."""
        if self.cuts is None:
            closed = gaps.closed_sectors(obj.x, obj.y, 2 * (self.ring.r_c + 2 * self.ring.support), [self.grasp_type])
            self.cuts = CutSets(obj.x, obj.y, self.ring, self.near.obstacles, (robot.x, robot.y), closed, self.near)
        return self.cuts

    def rank_bound(self, gaps: Openings) -> float:
        """An upper bound on _rank of its CutSets without building them: the best D of the ring's samples in the walls'
        domain on the bearings clutter does not close to it (the closed wedges only take samples away)."""
        if len(self.near.idx) == 0:
            return 1.0
        keep = gaps.open_at(self.near.samples.bearings_deg, [self.grasp_type])
        return min(1.0, self.near.samples.best_in(self.near.domain, keep) / self.ring.r_in)


def _best_first(options: list[_Option], obj: Point3D, robot: Pose2D, gaps: Openings) -> Iterator[_Option]:
    """The options by sampled c* (best first), then the wider ring, then the order of GRASP_TYPES, each c* worked out
    only as far as the order needs: every option starts at the bound 1, is then bounded by rank_bound() and only then
    gets its CutSets and exact _rank; an option comes out once its exact key is ahead of every other's bound. Mostly
    the type grounded is the only one whose closed wedges and domain are built."""
    heap = [((-1.0, -o.ring.support, o.k), 0) for o in options]
    by_k = {o.k: o for o in options}
    heapq.heapify(heap)
    while heap:
        (_, support, k), level = heapq.heappop(heap)
        option = by_k[k]
        if level == 2:
            yield option
            continue
        better = option.rank_bound(gaps) if level == 0 else _rank(option.cuts_among(obj, robot, gaps))
        heapq.heappush(heap, ((-better, support, k), level + 1))


def ground_grasp(obj: Point3D, robot: Pose2D, obstacles: Obstacles, profile: RobotProfile, e: float,
                 clutter: Sequence[Box] = (), target_yaw: float | None = None, exclude: Sequence[str] = (),
                 failed: Sequence[FailedFrom] = (), sweep: bool = True) -> GraspGrounding:
    """Ground a grasp of the object at `obj` among `obstacles`, error budget e = e_nav + e_obj. With nothing known
    of the surface this is the thesis's construction on the HDZ-g. Objects of `clutter` on the same surface, the
    target's own footprint yaw, the types already `exclude`d (the base could not reach where they work) and the
    bearings a grasp of a type `failed` from close grasp types by bearing (clutter.py; the top grasp's sweep only
    with `sweep`); then each open type's own ring, less the bearings where it is closed, is ranked by its
    sampled c* (then the wider ring, then the order of GRASP_TYPES), and the best that has a pose gives p* and R*
    (docs/clutter.md)."""
    layer = profile.layer_at(obj.z)
    if not clutter and target_yaw is None and not exclude and not failed:
        reach_of_margin(e, layer)
        return _ground_on(CutSets(obj.x, obj.y, layer, obstacles, (robot.x, robot.y)), robot, profile, e, list(GRASP_TYPES))
    gaps = openings(obj, clutter, target_yaw, failed, sweep)
    open_types = [t for t in gaps.types if t not in exclude]
    if not open_types:
        tried = [*exclude, *(f"{f.grasp_type} from {f.bearing_deg:.0f} deg" for f in failed)]
        raise NoCollisionFreePose(f"clutter blocks every grasp type of the object at ({obj.x:g}, {obj.y:g}) from every side"
                                  + (f" left untried ({', '.join(tried)} failed)" if tried else ""))
    why: list[str] = []
    options: list[_Option] = []
    rings = _Rings(obj, robot, obstacles)
    for k, t in enumerate(open_types):
        ring = layer.for_types([t])
        if e >= ring.support - ring.plateau:
            why.append(f"{t}: its ring ({ring.r_c - ring.support:.2f}-{ring.r_c + ring.support:.2f} m) is too thin for errors of {e:g} m")
            continue
        options.append(_Option(k, t, ring, rings))
    for option in _best_first(options, obj, robot, gaps) if len(options) > 1 else options:
        try:
            g = _ground_on(option.cuts_among(obj, robot, gaps), robot, profile, e, [option.grasp_type])
        except NoCollisionFreePose as exc:
            why.append(f"{option.grasp_type}: {exc}")
            continue
        if g.region.polygon.is_empty:  # the closed bearings left p* a point but no region round it
            why.append(f"{option.grasp_type}: the bearings left open to it leave no region")
            continue
        return g
    raise NoCollisionFreePose("no grasp type leaves a base pose: " + "; ".join(why))


def reach_check(pose: Pose2D, obj: Point3D, profile: RobotProfile, e: float, open_types: Sequence[str] = GRASP_TYPES) -> ReachCheck:
    """Grasp from `pose` when R(pose) > (e_nav + e_obj) / s (thesis eq. 4.4), R that of the ring of the open
    grasp types (the HDZ-g's with all four)."""
    layer = profile.layer_at(obj.z).for_types(list(open_types))
    reach = reachability(pose.x, pose.y, pose.yaw, obj.x, obj.y, layer, profile)
    threshold = e / layer.support
    return ReachCheck(reach, threshold, reach > threshold, layer.name)
