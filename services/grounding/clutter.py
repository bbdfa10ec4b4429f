"""Which grasp types clutter leaves open, and from which bearings (beyond the thesis: docs/clutter.md).

Objects standing around the target on the same surface block the arm, not the base: a side grasp (front,
left, right; thesis 3.1.1) comes in along a corridor on one side of the object, its forearm over the base's
side of it, a top grasp lowers its fingers on both sides of it. Seen from the object, a base at bearing phi approaches front from phi, left from
phi - 90 deg and right from phi + 90 deg; the top grasp's fingers close across phi. A type is closed at a
bearing when a clutter footprint that stands high enough reaches into its corridor there. Footprint
outlines are sampled every SAMPLE metres, so a corridor is missed by at most that much. When the target's own
footprint yaw is known, a side grasp is also closed where its approach is not square to a face of the target:
the hand meets the box's corner otherwise.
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
TOP_FINGERS_ABOVE = 0.045
"""The top grasp's finger tips stop this far above the object's centre (a 0.2 m milk box held 3 cm under its top,
the tips 2.5 cm further down): clutter whose top is lower leaves them room."""
TOP_SWEEP_ALONG = (0.065, 0.285)
TOP_SWEEP_ACROSS = (0.04, 0.16)
TOP_SWEEP_ABOVE = 0.09
"""On the way to a top grasp's pre-grasp the open fingers sweep down over the base's side of the object: two strips
this far along towards the base and this far either side of the approach line, meeting clutter whose top comes
within 1 cm of the object's (the milk box's top is 0.1 m above its centre)."""
OFFSET_DEG = {"front": 0.0, "left": -90.0, "right": 90.0}
SQUARE_TOL_DEG = 6.0
"""How far off square to a face of the target a side grasp may come in. The simulated hand plans a side grasp of
the milk box up to 9 deg off square and not at 12 deg (its palm meets the corner, services/sim/tests/
test_frs_motion.py); 6 deg keeps a base e_nav = 5 cm off at 0.8 m (3.6 deg of bearing) inside that."""
TOP_SQUARE_TOL_DEG = 28.0
"""How far off square to a face of the target a top grasp may close. The simulated fingers pinch the milk box from
above and hold it through the retreat up to 33 deg off square; at 36-45 deg they close on its vertical edges, it
pivots and is dropped on the way to the carry pose (services/sim/tests/test_grasp_motion.py); 28 deg keeps a base
e_nav = 5 cm off at 0.65 m (4.4 deg of bearing) inside that."""
FAILED_HALF_WIDTH_DEG = 12.0
"""A grasp type that failed from a base at some bearing is closed this far either side of it: what stopped the arm
(a 7 cm box 0.1-0.25 m from the object, in a corridor 0.16 m wide) stops it over about that much bearing, and the
base's own error (5 cm at 0.8 m, 3.6 deg) lies inside it."""


_BEARINGS = np.arange(0.0, 360.0, BEARING_STEP_DEG)
_COS, _SIN = np.cos(np.radians(_BEARINGS))[:, None], np.sin(np.radians(_BEARINGS))[:, None]
_BEARINGS.flags.writeable = False


@dataclass(frozen=True)
class FailedFrom:
    """A grasp with this type failed from a base standing at this bearing (deg) from the object, or the base could
    not get there."""

    grasp_type: str
    bearing_deg: float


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

    def open_at(self, bearings_deg: np.ndarray, types: Sequence[str]) -> np.ndarray:
        """Whether each bearing (deg) may be open to some type of `types`: False only well inside (1e-6 deg) the wedge
        closed_sectors() builds round a closed bearing, so a point where this is False lies in no open sector."""
        shut = ~np.logical_or.reduce([self.open[t] for t in types])
        steps = (np.asarray(bearings_deg) - self.bearings[0]) / BEARING_STEP_DEG
        nearest = np.rint(steps)
        return ~(shut[nearest.astype(int) % len(shut)] & (np.abs(steps - nearest) * BEARING_STEP_DEG < BEARING_STEP_DEG / 2 - 1e-6))

    def closed_sectors(self, cx: float, cy: float, radius: float, types: Sequence[str] = GRASP_TYPES) -> BaseGeometry:
        """The wedges around (cx, cy), out to `radius`, of the bearings where every type of `types` is closed: one
        polygon per run of closed bearings (so that neighbouring bearings leave no slivers between them)."""
        shut = ~np.logical_or.reduce([self.open[t] for t in types])
        if not shut.any():
            return shapely.Polygon()
        n = len(shut)
        if shut.all():
            return shapely.Point(cx, cy).buffer(radius)
        first = int(np.flatnonzero(~shut)[0])  # start the sweep on an open bearing: runs do not wrap round
        swept = np.roll(shut, -first)
        edges = np.diff(np.r_[False, swept, False].astype(np.int8))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        far = radius / math.cos(math.radians(BEARING_STEP_DEG / 2))
        counts = stops - starts + 1  # a run of k closed bearings: k + 1 arc points
        run = np.repeat(np.arange(len(starts)), counts)
        step = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        lo = self.bearings[(starts + first) % n] - BEARING_STEP_DEG / 2
        angles = np.radians(lo[run] + BEARING_STEP_DEG * step)
        arcs = np.column_stack([cx + far * np.cos(angles), cy + far * np.sin(angles)])
        rings = np.insert(arcs, np.cumsum(counts) - counts, (cx, cy), axis=0)  # each wedge from the centre
        wedges = shapely.polygons(shapely.linearrings(rings, indices=np.repeat(np.arange(len(starts)), counts + 1)))
        return shapely.multipolygons(wedges)  # runs apart from each other: the wedges meet at the centre only


def _outline_points(boxes: Sequence[Box]) -> np.ndarray:
    """Points at most SAMPLE metres apart on the footprint outlines (x, y, top height), the boxes with as many points a
    side laid out together (their order does not matter: only whether any point hits)."""
    counts = np.array([max(1, math.ceil(max(box.l, box.w) / SAMPLE)) for box in boxes], dtype=int)
    corners = np.array([box.corners() for box in boxes]).reshape(-1, 4, 2)
    heights = np.array([box.h for box in boxes])
    out = []
    for n in np.unique(counts):
        pick = counts == n
        start = corners[pick][:, :, None, :]
        f = np.arange(n)[None, None, :, None] / n
        pts = (start + (np.roll(corners[pick], -1, axis=1)[:, :, None, :] - start) * f).reshape(-1, 2)
        out.append(np.column_stack([pts, np.repeat(heights[pick], 4 * n)]))
    return np.concatenate(out) if out else np.zeros((0, 3))


def openings(obj: Point3D, clutter: Sequence[Box], target_yaw: float | None = None, failed: Sequence[FailedFrom] = (),
             sweep: bool = True) -> Openings:
    """The grasp types each bearing leaves open around the object at `obj` among `clutter` (footprints with
    their top heights) and, if its footprint's yaw (deg) is given, square to its faces (a box whose sides both fit
    between the open fingers, as every object of the maps does), less FAILED_HALF_WIDTH_DEG either side of where a
    grasp of a type has `failed`; all open with none of these. Without `sweep` the top grasp's sweep is left out:
    it hits at some distances of the base only (docs/clutter.md), where the rest of the model holds at all."""
    gaps = _clutter_openings(obj, clutter, target_yaw, sweep)
    for f in failed:
        off = (gaps.bearings - f.bearing_deg + 180.0) % 360.0 - 180.0
        gaps.open[f.grasp_type] &= np.abs(off) > FAILED_HALF_WIDTH_DEG
    return gaps


def _clutter_openings(obj: Point3D, clutter: Sequence[Box], target_yaw: float | None, sweep: bool) -> Openings:
    """The openings that clutter and the target's squareness leave (openings(), before the failed grasps)."""
    bearings = _BEARINGS
    square = top_square = np.ones(bearings.size, dtype=bool)
    if target_yaw is not None:
        off = np.abs((bearings - target_yaw + 45.0) % 90.0 - 45.0)
        square, top_square = off <= SQUARE_TOL_DEG, off <= TOP_SQUARE_TOL_DEG
    pts = _outline_points(clutter)
    if len(pts) == 0:
        return Openings(bearings, {t: top_square.copy() if t == "top" else square.copy() for t in GRASP_TYPES})
    dx, dy = pts[:, 0] - obj.x, pts[:, 1] - obj.y
    side_high = pts[:, 2] > obj.z - SIDE_CLEAR_BELOW
    along, across = _towards(dx, dy)
    near_line = (across <= SIDE_HALF_WIDTH) & (across >= -SIDE_HALF_WIDTH)  # |across| <= w, without an array of |across|
    forearm = (along >= 0) & (along <= FOREARM_LENGTH) & (across <= FOREARM_HALF_WIDTH) & (across >= -FOREARM_HALF_WIDTH) & side_high
    narrow = (along <= SIDE_HALF_WIDTH) & (along >= -SIDE_HALF_WIDTH)  # left's and right's corridors: across their approach
    corridors = {"front": (along >= -SIDE_BEHIND) & (along <= SIDE_LENGTH) & near_line,
                 "left": (across <= SIDE_BEHIND) & (across >= -SIDE_LENGTH) & narrow,
                 "right": (across >= -SIDE_BEHIND) & (across <= SIDE_LENGTH) & narrow}  # the bearing turned by OFFSET_DEG
    out = {t: _clear((hit & side_high) | forearm) & square for t, hit in corridors.items()}
    fingers = ((along <= TOP_HALF_ALONG) & (along >= -TOP_HALF_ALONG) & (across <= TOP_HALF_ACROSS) & (across >= -TOP_HALF_ACROSS)
               & (pts[:, 2] > obj.z + TOP_FINGERS_ABOVE))
    strips = ((across >= TOP_SWEEP_ACROSS[0]) & (across <= TOP_SWEEP_ACROSS[1])) | ((across <= -TOP_SWEEP_ACROSS[0]) & (across >= -TOP_SWEEP_ACROSS[1]))
    swept = sweep & ((along >= TOP_SWEEP_ALONG[0]) & (along <= TOP_SWEEP_ALONG[1]) & strips & (pts[:, 2] > obj.z + TOP_SWEEP_ABOVE))
    out["top"] = _clear(fingers | swept) & top_square
    return Openings(bearings, {t: out[t] for t in GRASP_TYPES})


def _towards(dx: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (dx, dy) as (along, across) each bearing of the openings: a (bearings, points) pair of arrays, built in
    place (arrays of this size are fresh memory from the system each time, and touching it costs more than the sums)."""
    along = dx * _COS
    term = dy * _SIN
    along += term
    across = dy * _COS
    np.multiply(dx, _SIN, out=term)
    across -= term
    return along, across


def _clear(hit: np.ndarray) -> np.ndarray:
    """Per bearing (row), whether no point hit."""
    return np.logical_not(np.asarray(hit).any(axis=1))
