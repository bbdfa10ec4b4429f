"""Messages of the kb service (the semantic knowledge base): requests, replies and change events.

Changes are a tagged union on the field `kind`; `update` takes one `UpdateRequest(change=...)`,
and every accepted change (and every reset) is published on `srs/v1/kb/events` as a `KbEvent`.
"""

from __future__ import annotations

from typing import Literal

import msgspec

from shared.environment import Furniture, GraspableObject, Place
from shared.geometry import Cylinder, Outline, Point2, Point3D, Wall

ObjectStatus = Literal["on_workspace", "grasped", "on_tray", "delivered", "unknown"]


class ObjectInfo(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """What the KB believes about a graspable object; `location` is its centre (z = altitude).

    `parent` is the furniture piece it stands on ("" unless status is on_workspace); `detected`
    says whether the location was seen by the robot or is the KB's estimate.
    """

    name: str
    cls: str
    status: ObjectStatus
    parent: str
    location: Point3D
    l: float
    w: float
    h: float
    yaw: float
    detected: bool
    not_found_on: list[str] = []


class LocationRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """location_of(obj): where the KB believes `obj` is."""

    obj: str


class SpatialInfoRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """spatial_info_of(furniture): one piece by name, or every piece when None."""

    furniture: str | None = None


class SpatialInfoReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Furniture boxes plus the map's walls and round obstacles (the grounding's obstacles)."""

    map: str
    furniture: list[Furniture]
    walls: list[Wall]
    cylinders: list[Cylinder]


class WorkspaceRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """workspace_of(obj): the furniture surfaces where `obj` may be."""

    obj: str


class Workspace(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A candidate workspace: the piece, the class prior that `obj` is stored there, whether it is the current belief."""

    furniture: Furniture
    likelihood: float
    believed: bool


class WorkspaceReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Candidate workspaces, most likely first (the believed one leads); not-found ones are left out."""

    obj: str
    workspaces: list[Workspace]


class ObjectsRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """objects(): every graspable object the KB knows."""


class ObjectsReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Every graspable object, sorted by name."""

    objects: list[ObjectInfo]


class PlacesRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """places(): the named places and where the robot is."""


class PlacesReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Named places (home, order, charging) and the place or workspace the robot is near."""

    places: list[Place]
    robot_at: str


class FactsRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """facts(obj): the planner's initial state, for every item or only for `obj`."""

    obj: str | None = None


class Atom(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A ground atom: its predicate then its arguments."""

    terms: list[str]


class FactsReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """PDDL objects by type ("item", "workspace", "place") and ground atoms; `positions` says where
    each workspace and place is on the floor plan, so the planner can weigh travel by distance."""

    objects: dict[str, list[str]]
    atoms: list[Atom]
    positions: dict[str, Point2] = {}

    def atom_lists(self) -> list[list[str]]:
        """The atoms as [predicate, arg...] lists, as the planner takes them."""
        return [a.terms for a in self.atoms]

    def position_table(self) -> dict[str, tuple[float, float]]:
        """The positions as (x, y) in metres, as the planner takes them."""
        return {name: (p.x, p.y) for name, p in self.positions.items()}


class Detected(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="detected"):
    """The robot saw `obj` on `workspace` with its centre at (x, y, z)."""

    obj: str
    workspace: str
    x: float
    y: float
    z: float


class NotFound(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="not_found"):
    """The robot searched `workspace` and did not see `obj`."""

    obj: str
    workspace: str


class Grasped(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="grasped"):
    """`obj` is in the gripper."""

    obj: str


class OnTray(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="on_tray"):
    """`obj` was put on the robot's tray."""

    obj: str


class Delivered(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="delivered"):
    """`obj` was handed to the user."""

    obj: str


class Moved(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="moved"):
    """The robot is now near `to`: a named place or a furniture piece."""

    to: str


class Stands(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="stands"):
    """The robot's base now stands at (x, y) on the map (told after each drive): a fleet's other robots ground round it."""

    x: float
    y: float


class Reserve(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="reserve"):
    """The robot is heading for `parts` (the outlines of its grounded base region's parts; none: it reserves
    nothing now), keeping `margin` from the others': refused (unavailable) while another robot's region is closer."""

    parts: list[Outline]
    margin: float = 0.0


class Reset(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True, tag_field="kind", tag="reset"):
    """reset(map, objects, robot): load a shipped map and the ontology, robot at home; `objects` overrides the map's
    beliefs. A fleet's robots other than `robot` (whose task resets; "" the home's one robot) keep where they are
    and what they hold: one robot's reset does not wipe the others' state."""

    map: str
    objects: list[GraspableObject] | None = None
    robot: str = ""


Change = Detected | NotFound | Grasped | OnTray | Delivered | Moved | Stands | Reserve


class UpdateRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """update(change, robot): feedback from a coordinator; `robot` names whose (a fleet's robot, by the name its
    keys carry), "" the home's one robot."""

    change: Change
    robot: str = ""


class RobotsRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """robots(): where each robot the KB knows is and what it holds."""


class RobotState(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """A robot as the KB knows it: the place or furniture piece it is near, what its gripper holds, its tray, the
    region it is heading for (with the margin it keeps from the others'), if any, and where its base last stood."""

    name: str
    at: str = ""
    holding: list[str] = []
    tray: list[str] = []
    reserved: list[Outline] = []
    """The outlines of the parts of the region the robot is heading for."""
    margin: float = 0.0
    stands: Point2 | None = None
    """Where the robot's base stood at the end of its last drive (None: not told since the KB's reset)."""


class RobotsReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Every robot the KB knows (the home's own first), by name."""

    robots: list[RobotState]


class UpdateReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The change was applied and is durable; `version` counts the KB's accepted changes."""

    version: int


class ResetReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """The map now loaded, with its counts, and the KB version after the reset."""

    map: str
    furniture: int
    objects: int
    version: int


class KbEvent(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """Published on `events` after each accepted change or reset, in version order."""

    version: int
    change: Change | Reset


class SparqlRequest(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """sparql(query): a read-only SELECT or ASK; at most `max_rows` rows (the server caps it too)."""

    query: str
    max_rows: int = 1000


class Row(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """One SELECT row: a term per variable in N-Triples syntax, "" when unbound (no term is empty)."""

    terms: list[str]


class SparqlReply(msgspec.Struct, omit_defaults=True, forbid_unknown_fields=True, frozen=True):
    """SELECT rows or the ASK answer; `truncated` if capped."""

    form: Literal["select", "ask"]
    variables: list[str] = []
    rows: list[Row] = []
    boolean: bool | None = None
    truncated: bool = False
