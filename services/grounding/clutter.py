"""Which grasp types clutter leaves open, and from which bearings (beyond the thesis: docs/clutter.md).

Objects standing around the target on the same surface block the arm, not the base: a side grasp (front,
left, right; thesis 3.1.1) comes in along a corridor on one side of the object, its forearm over the base's
side of it, a top grasp lowers its fingers on both sides of it. Seen from the object, a base at bearing phi approaches front from phi, left from
phi - 90 deg and right from phi + 90 deg; the top grasp's fingers close across phi. A type is closed at a
bearing when a clutter footprint that stands high enough reaches into its corridor there. Footprint
outlines are sampled every SAMPLE metres, so a corridor is missed by at most that much.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from shared.geometry import Box, Point3D
from shared.messages.grounding import GRASP_TYPES

BEARING_STEP_DEG = 2.0
SAMPLE = 0.01
SIDE_LENGTH = 0.25
"""How far from the object's centre a side approach's corridor reaches: the pre-grasp (up to 12 cm) and the hand."""
SIDE_HALF_WIDTH = 0.08
"""Half the corridor's width: the open fingers (0.12 m apart) and their pads, with a margin."""
SIDE_BEHIND = 0.04
"""The corridor also reaches this far past the object's centre: the finger tips go beyond it."""
FOREARM_LENGTH = 0.18
FOREARM_HALF_WIDTH = 0.10
"""The arm comes from the base: its forearm passes over this stretch of the object's base side whatever the type."""
SIDE_CLEAR_BELOW = 0.05
"""A side approach passes over clutter whose top is this much below the object's centre."""
TOP_HALF_ACROSS = 0.09
TOP_HALF_ALONG = 0.03
"""The top grasp's fingers come down in a box this long across the bearing and this wide along it."""
OFFSET_DEG = {"front": 0.0, "left": -90.0, "right": 90.0}


@dataclass(frozen=True)
class Openings:
    """Per grasp type, whether it is open at each bearing (degrees from the object, every BEARING_STEP_DEG)."""

    bearings: np.ndarray
    open: dict[str, np.ndarray]

    @property
    def types(self) -> list[str]:
        """The grasp types open at one bearing at least."""
        return [t for t in GRASP_TYPES if self.open[t].any()]

    @property
    def any_open(self) -> np.ndarray:
        """Whether some grasp type is open at each bearing."""
        return np.logical_or.reduce([self.open[t] for t in GRASP_TYPES])

    def closed_sectors(self, cx: float, cy: float, radius: float) -> BaseGeometry:
        """The wedges around (cx, cy), out to `radius`, of the bearings where every type is closed: one polygon per
        run of closed bearings (so that neighbouring bearings leave no slivers between them)."""
        shut = ~self.any_open
        if not shut.any():
            return shapely.Polygon()
        n = len(shut)
        if shut.all():
            return shapely.Point(cx, cy).buffer(radius)
        first = int(np.flatnonzero(~shut)[0])  # start the sweep on an open bearing: runs do not wrap round
        order = [(first + k) % n for k in range(n)]
        runs: list[list[int]] = []
        for prev, cur in zip([order[-1], *order[:-1]], order, strict=True):
            if shut[cur]:
                if not shut[prev] or not runs:
                    runs.append([])
                runs[-1].append(cur)
        far = radius / math.cos(math.radians(BEARING_STEP_DEG / 2))
        wedges = []
        for run in runs:
            lo = float(self.bearings[run[0]]) - BEARING_STEP_DEG / 2
            angles = np.radians(lo + BEARING_STEP_DEG * np.arange(len(run) + 1))
            arc = [(cx + far * math.cos(a), cy + far * math.sin(a)) for a in angles]
            wedges.append(shapely.Polygon([(cx, cy), *arc]))
        return shapely.union_all(wedges)


def _outline_points(boxes: Sequence[Box]) -> np.ndarray:
    """Points every SAMPLE metres on the footprint outlines (x, y, top height)."""
    out = []
    for box in boxes:
        ring = shapely.LineString([*box.corners(), box.corners()[0]])
        n = max(4, math.ceil(ring.length / SAMPLE))
        pts = shapely.get_coordinates(shapely.line_interpolate_point(ring, np.linspace(0.0, ring.length, n, endpoint=False)))
        out.append(np.column_stack([pts, np.full(len(pts), box.h)]))
    return np.concatenate(out) if out else np.zeros((0, 3))


def openings(obj: Point3D, clutter: Sequence[Box]) -> Openings:
    """The grasp types each bearing leaves open around the object at `obj` among `clutter` (footprints with
    their top heights); all open with no clutter."""
    bearings = np.arange(0.0, 360.0, BEARING_STEP_DEG)
    pts = _outline_points(clutter)
    if len(pts) == 0:
        return Openings(bearings, {t: np.ones(bearings.size, dtype=bool) for t in GRASP_TYPES})
    dx, dy = pts[:, 0] - obj.x, pts[:, 1] - obj.y
    side_high = pts[:, 2] > obj.z - SIDE_CLEAR_BELOW
    top_high = pts[:, 2] > obj.z
    along, across = _towards(dx, dy, bearings)
    forearm = (along >= 0) & (along <= FOREARM_LENGTH) & (np.abs(across) <= FOREARM_HALF_WIDTH) & side_high
    out: dict[str, np.ndarray] = {}
    for t, offset in OFFSET_DEG.items():
        along, across = _towards(dx, dy, bearings + offset)
        out[t] = _clear(((along >= -SIDE_BEHIND) & (along <= SIDE_LENGTH) & (np.abs(across) <= SIDE_HALF_WIDTH) & side_high) | forearm)
    along, across = _towards(dx, dy, bearings)
    out["top"] = _clear((np.abs(along) <= TOP_HALF_ALONG) & (np.abs(across) <= TOP_HALF_ACROSS) & top_high)
    return Openings(bearings, {t: out[t] for t in GRASP_TYPES})


def _towards(dx: np.ndarray, dy: np.ndarray, bearings_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (dx, dy) as (along, across) each bearing: a (bearings, points) pair of arrays."""
    a = np.radians(bearings_deg)[:, None]
    return dx * np.cos(a) + dy * np.sin(a), -dx * np.sin(a) + dy * np.cos(a)


def _clear(hit: np.ndarray) -> np.ndarray:
    """Per bearing (row), whether no point hit."""
    return np.logical_not(np.asarray(hit).any(axis=1))
