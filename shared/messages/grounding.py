"""Messages of the two grounding services (thesis Chs. 4–6; docs/design.md §2–3).

grounding-grasp: `ground` (GraspRequest -> GraspReply), ground(near, base_region(grasp(Obj))), and
`reach` (ReachRequest -> ReachReply), the re-check after detection. grounding-scan: `ground`
(ScanRequest -> ScanReply), ground(near, base_poses(search(workspace_of(Obj)))). Yaw in degrees.
"""

from __future__ import annotations

from typing import Literal

import msgspec

from shared.geometry import Box, Cylinder, Outline, Point2, Point3D, Pose2D, Wall
from shared.messages.sim import GraspTypeName

GRASP_TYPES: tuple[GraspTypeName, ...] = ("front", "top", "left", "right")
"""The four grasp types of thesis 3.1.1."""


class Person(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A person seen near the robot: position, velocity (m/s) and body radius."""

    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0
    r: float = 0.25
    name: str = ""


class FailedGrasp(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A grasp of this type failed from a base standing at this bearing (deg) from the object, or the base could not
    get there."""

    grasp_type: GraspTypeName
    bearing_deg: float


RESERVED_BY = "reserved by "
"""How a grasp reply's bounded_by names another robot's reserved region: "reserved by r2"."""
STANDING_ROBOT = "robot "
"""How it names another robot standing still: "robot r2"."""


class Reserved(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A region another robot of the fleet is heading for (its parts' outlines): it may stand anywhere in it, so a
    base centre keeps `margin` from it (both bodies' radii and the clearance between them; services/grounding/reserved.py)."""

    robot: str
    parts: list[Outline]
    margin: float


class Standing(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Where another robot of the fleet stands: a base centre keeps `margin` from (x, y) (both bodies' radii and the
    clearance between them)."""

    robot: str
    x: float
    y: float
    margin: float


class GraspRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Ground a grasp: give `object_id` (the KB supplies object and obstacles) or `object` with explicit
    obstacles; `furniture` includes the piece holding the object. Also the format of a scene file."""

    robot: Pose2D
    object: Point3D | None = None
    object_id: str = ""
    furniture: list[Box] = []
    cylinders: list[Cylinder] = []
    walls: list[Wall] = []
    e_nav: float = 0.02
    e_obj: float = 0.005
    profile: str = "cob3"
    clutter: list[Box] = []
    """Other objects on the object's surface (footprint, yaw and top height h): they close the grasp types whose
    approach they block (docs/clutter.md)."""
    object_yaw: float | None = None
    """The object's own footprint yaw (deg), if known: a side grasp comes in only square to one of its faces, and the
    region is then built per grasp type (docs/clutter.md)."""
    failed: list[FailedGrasp] = []
    """Grasps that failed (or whose goal the base could not reach): each closes its type round the bearing it was
    tried from, so the region is built for it elsewhere or for another type (docs/clutter.md)."""
    sweep: bool = True
    """Whether the top grasp's sweep, the conservative part of the clutter model, closes bearings (docs/clutter.md):
    false to ground once more without it when the clutter leaves no grounding."""
    people: list[Person] = []
    arrive_s: float = 0.0
    """People around and the time until the robot arrives: each is an obstacle grown along their velocity over
    that time (thesis §7.2.1's adaptive fuzzy constraints; services/grounding/people.py)."""
    reserved: list[Reserved] = []
    """The regions the fleet's other robots are heading for: obstacles like furniture, so two robots' regions keep
    their bodies apart."""
    standing: list[Standing] = []
    """Where the fleet's other robots stand: each a disc of its margin, so a robot standing still is not driven into."""


class Ring(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A closed ring of a polygon, its first point repeated last (as GeoJSON has it)."""

    points: list[Point2]


class Polygon(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A polygon: its outer ring first, then its holes."""

    rings: list[Ring]


class MultiPolygon(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A MultiPolygon geometry: GeoJSON's, each level of nesting an object so that Foxglove can show it."""

    polygons: list[Polygon]
    type: Literal["MultiPolygon"]  # no default, so that it is always written

    def coordinates(self) -> list[list[list[tuple[float, float]]]]:
        """GeoJSON's coordinates: polygons of rings of (x, y) positions, outer ring first."""
        return [[Point2.pairs(r.points) for r in poly.rings] for poly in self.polygons]

    def outlines(self) -> list[Outline]:
        """Each polygon's outer ring as an Outline (its first point not repeated): the parts a robot may end in, as
        a reservation carries them."""
        return [Outline(poly.rings[0].points[:-1]) for poly in self.polygons]


class GraspReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Optimal base pose p* and region R*: c = C~(p*), c_star = max C~ on the plateau, R(L), alpha, branch
    (1: c >= R(L), 2: c < R(L)); R* analytically is the band [inner, outer] around `centre` cut at level c
    by `bounded_by`, and `region` is its polygon. `object` is the location used, `layer` its FRS layer."""

    pose: Pose2D
    c: float
    c_star: float
    RL: float
    alpha: float
    branch: int
    band: tuple[float, float]
    centre: tuple[float, float]
    bounded_by: list[str]
    region: MultiPolygon
    object: Point3D
    layer: str
    open_types: list[str] = msgspec.field(default_factory=lambda: list(GRASP_TYPES))
    """The grasp types the ring and the region were built from: all four (the HDZ-g) without clutter."""


class ReachRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """How well the base `pose` reaches the (detected) object at `object` (thesis eq. 4.4; docs/design.md §2.5),
    with the ring of the grasp types the grounding left open."""

    pose: Pose2D
    object: Point3D
    e_nav: float = 0.02
    e_obj: float = 0.005
    profile: str = "cob3"
    open_types: list[str] = msgspec.field(default_factory=lambda: list(GRASP_TYPES))


class ReachReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """R(pose) against the FRS of the object, the threshold (e_nav + e_obj) / s, and whether to grasp from here."""

    reach: float
    threshold: float
    grasp_here: bool
    layer: str


class ScanRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Ground a search: give `object_id` (the KB supplies workspace and obstacles; `workspace` picks one of
    its candidates, default the most likely) or `workspace` naming a piece of the explicit `furniture`."""

    robot: Pose2D
    object_id: str = ""
    workspace: str = ""
    furniture: list[Box] = []
    cylinders: list[Cylinder] = []
    walls: list[Wall] = []
    profile: str = "cob3"


class RejectedPose(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A scan candidate the filter dropped, and why."""

    x: float
    y: float
    yaw: float
    reason: str


class ScanReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Scan poses for `workspace`, the nearest to the robot first, and the rejected candidates."""

    workspace: str
    poses: list[Pose2D]
    rejected: list[RejectedPose]
