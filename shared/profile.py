"""Robot profiles: the data that fixes a robot's Fuzzy Reachability Space (thesis Ch. 3; docs/design.md §2.1).

A profile is a JSON file `shared/profiles/<name>.json`:

    {
     "name": "cob3",
     "description": "free text",
     "working_direction_deg": 180,      # where the arm works, relative to the base heading (COB3: its back)
     "orientation_tolerance_deg": 10,   # O(dtheta) is 1 at 0 and falls linearly to 0 at +-this angle
     "base_radius": 0.3,                # the base's footprint, a disc round base_link (m): what another robot keeps clear of
     "layers": [                        # by object altitude z: z_min <= z < z_max (null = unbounded)
      {"name": "top", "z_min": 1.10, "z_max": null, "reachable": false},
      {"name": "higher-middle", "z_min": 0.85, "z_max": 1.10, "reachable": true,
       "r_c": 0.80,                     # ring centre radius (m): distance base centre -> object
       "plateau": 0.03535,              # plateau half-width p: C(d) = 1 for |d - r_c| <= p
       "support": 0.0707}               # support half-width s: C(d) > 0 for |d - r_c| < s
     ],
     "scan": {"d_robot": 0.6, "h_sensor": 1.4, "fov_deg": 45, "clearance": 0.5}   # optional, thesis §6.1.2 values
    }

Unreachable layers need no ring values. The simulator's derived profile uses the same format.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import msgspec

from shared.catalogue import UnknownName, checked_name
from shared.errors import DomainError
from shared.messages.errors import ErrorCode


class BadProfile(DomainError):
    """A profile file that breaks the format: bad numbers, rings out of order."""

    code: ErrorCode = "bad_request"


class UnknownProfile(DomainError):
    """No robot profile of that name ships."""

    code: ErrorCode = "not_found"


class UnreachableAltitude(DomainError):
    """The object's altitude lies in a layer where the FRS is empty (R = 0 everywhere)."""

    code: ErrorCode = "unreachable"


def intersect_rings(rings: list[tuple[float, float, float]]) -> tuple[float, float, float] | None:
    """(r_c, plateau, support) of the intersection of rings given as (r_c, plateau, support): the overlap of their
    support bands, its plateau the smallest plateau but at most half the support; None if they do not overlap."""
    inner = max(r_c - s for r_c, _, s in rings)
    outer = min(r_c + s for r_c, _, s in rings)
    if outer <= inner:
        return None
    r_c, support = (inner + outer) / 2, (outer - inner) / 2
    return round(float(r_c), 4), round(float(min(min(p for _, p, _ in rings), support / 2)), 4), round(float(support), 4)


class TypeRing(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """The ring of one grasp type's own workspace in a layer (thesis 3.1.1 builds the FRS from four grasp types
    and keeps only their intersection, the HDZ-g; kept apart here so that clutter can close some, docs/clutter.md)."""

    grasp_type: str
    r_c: float
    plateau: float
    support: float


ERROR_SHARE = 0.9
"""The share of a ring's support margin s - p that a fetch's error budget is held under (Layer.error_budget)."""


class Layer(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """One height layer of a multi-layer FRS: its altitude interval and, if reachable, its ring (that of the
    HDZ-g) and optionally the rings of each grasp type's own workspace."""

    name: str
    z_min: float | None
    z_max: float | None
    reachable: bool
    r_c: float = 0.0
    plateau: float = 0.0
    support: float = 0.0
    grasp_types: list[TypeRing] = []

    @property
    def r_in(self) -> float:
        """Inner plateau radius, also d_max of the fuzzy constraints (eq. 4.6)."""
        return self.r_c - self.plateau

    @property
    def r_out(self) -> float:
        """Outer plateau radius."""
        return self.r_c + self.plateau

    def contains(self, z: float) -> bool:
        """Whether altitude z falls in [z_min, z_max)."""
        return (self.z_min is None or z >= self.z_min) and (self.z_max is None or z < self.z_max)

    def error_budget(self, e: float, per_type: bool) -> float:
        """e = e_nav + e_obj held under ERROR_SHARE of the support margin s - p of the HDZ-g or, grounding `per_type`,
        of the widest type's ring: eq. 5.9 needs e < s - p; a thinner type's ring is left out of the grounding, and
        larger errors are left to the reach re-check and re-grounding."""
        margins = [self.support - self.plateau] + ([r.support - r.plateau for r in self.grasp_types] if per_type else [])
        return min(e, ERROR_SHARE * max(margins))

    def for_types(self, open_types: Sequence[str]) -> Layer:
        """The layer with the ring from which every grasp type of `open_types` reaches: the intersection of
        their own rings. With all four types (or a profile that keeps no per-type rings) it is the layer itself,
        the HDZ-g ring of the thesis."""
        own = [r for r in self.grasp_types if r.grasp_type in open_types]
        if not own or len(own) < len(open_types) or len(open_types) == len(self.grasp_types):
            return self
        band = intersect_rings([(r.r_c, r.plateau, r.support) for r in own])
        if band is None:
            return self
        return msgspec.structs.replace(self, r_c=band[0], plateau=band[1], support=band[2])

    def bounds_text(self) -> str:
        """The interval as text, for error messages."""
        lo = "-inf" if self.z_min is None else f"{self.z_min:g}"
        hi = "inf" if self.z_max is None else f"{self.z_max:g}"
        return f"[{lo}, {hi})"


class ScanSensor(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """Scan-pose geometry of thesis §6.1.2 (docs/design.md §3): stand-off from the edge, sensor height, field of view, base clearance."""

    d_robot: float = 0.6
    h_sensor: float = 1.4
    fov_deg: float = 45.0
    clearance: float = 0.5


class RobotProfile(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """A robot's FRS shape (working direction, orientation tolerance, height layers, scan sensor) and its base's
    footprint radius, which the simulator builds its base from and a fleet keeps its robots apart by."""

    name: str
    working_direction_deg: float
    orientation_tolerance_deg: float
    base_radius: float
    layers: list[Layer]
    description: str = ""
    scan: ScanSensor = ScanSensor()

    def layer_at(self, z: float) -> Layer:
        """The layer holding altitude z; UnreachableAltitude if none or if it is unreachable."""
        for layer in self.layers:
            if layer.contains(z):
                if not layer.reachable:
                    raise UnreachableAltitude(
                        f"altitude {z:g} m is in layer {layer.name!r} {layer.bounds_text()}, unreachable by {self.name}"
                    )
                return layer
        raise UnreachableAltitude(f"altitude {z:g} m is in no layer of {self.name}")


PROFILES_DIR = Path(str(resources.files("shared") / "profiles"))
"""Where the shipped profiles live (the simulator writes its own there with `srs frs build`)."""


def profile_names() -> list[str]:
    """Names of the shipped profiles."""
    root = PROFILES_DIR
    return sorted(p.name.removesuffix(".json") for p in root.iterdir() if p.name.endswith(".json"))


def _check(profile: RobotProfile) -> RobotProfile:
    """Reject rings that cannot form a trapezoid (0 < p < s < r_c) and bad angles."""
    if not (math.isfinite(profile.working_direction_deg) and profile.orientation_tolerance_deg > 0):
        raise BadProfile(f"profile {profile.name!r}: bad working direction or orientation tolerance")
    if not (math.isfinite(profile.base_radius) and profile.base_radius > 0):
        raise BadProfile(f"profile {profile.name!r}: the base radius must be a positive number of metres")
    for layer in profile.layers:
        if layer.reachable and not (0 < layer.plateau < layer.support < layer.r_c):
            raise BadProfile(f"profile {profile.name!r} layer {layer.name!r}: need 0 < plateau < support < r_c")
        for ring in layer.grasp_types:
            if not (0 < ring.plateau < ring.support < ring.r_c):
                raise BadProfile(f"profile {profile.name!r} layer {layer.name!r} grasp type {ring.grasp_type!r}: need 0 < plateau < support < r_c")
    return profile


def decode_profile(data: bytes) -> RobotProfile:
    """Parse and check a profile from JSON bytes."""
    try:
        return _check(msgspec.json.decode(data, type=RobotProfile))
    except msgspec.DecodeError as exc:
        raise BadProfile(f"bad profile: {exc}") from exc


_cache: dict[str, RobotProfile] = {}


def load_profile(name: str) -> RobotProfile:
    """A shipped profile by name (e.g. 'cob3'); UnknownProfile lists the known names."""
    if name not in _cache:
        try:
            checked_name("robot profile", name, profile_names())
        except UnknownName as exc:
            raise (UnknownProfile if exc.code == "not_found" else BadProfile)(str(exc)) from None
        _cache[name] = decode_profile((PROFILES_DIR / f"{name}.json").read_bytes())
    return _cache[name]
