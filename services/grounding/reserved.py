"""Regions other robots are heading for, as obstacles to a robot's grounding (a fleet in one home): a robot may
stand anywhere in its reserved region R*, so another's base centre must keep out of R* grown by both bodies'
radii and the clearance between them; that, as the smallest box around it, is an obstacle like a piece of
furniture (thesis eq. 4.6), so two robots' grounded regions never put their bodies closer than the clearance.
A robot standing still is a disc of that margin round its base centre, as a person is (services/grounding/people.py)."""

from __future__ import annotations

import math

import shapely
from shapely.geometry.base import BaseGeometry

from services.grounding.errors import BadScene
from services.grounding.obstacles import Capsule
from shared.geometry import Box
from shared.messages.grounding import Reserved, Standing
from shared.outlines import outlines_region

RESERVED_HEIGHT = 2.0
"""A reserved footprint blocks at every height (a robot's body, not a low table)."""


def reserved_box(name: str, region: BaseGeometry, margin: float) -> Box:
    """The obstacle a region reserved by robot `name` is: the minimum rotated box around the region grown by
    `margin` (the two bodies' radii and the clearance kept between them)."""
    rect = shapely.minimum_rotated_rectangle(region.buffer(margin))
    (x0, y0), (x1, y1), (x2, y2) = list(rect.exterior.coords)[:3]
    length, width = math.dist((x0, y0), (x1, y1)), math.dist((x1, y1), (x2, y2))
    centre = rect.centroid
    yaw = math.degrees(math.atan2(y1 - y0, x1 - x0))
    return Box(f"reserved by {name}", float(centre.x), float(centre.y), yaw, length, width, RESERVED_HEIGHT)


def reserved_boxes(reserved: list[Reserved]) -> list[Box]:
    """The obstacles the other robots' reserved regions of a request are, a box per part; BadScene for an outline
    that is no polygon."""
    boxes = []
    for r in reserved:
        if not math.isfinite(r.margin) or r.margin < 0:
            raise BadScene(f"the region reserved by {r.robot!r} keeps a margin of 0 m or more")
        for part in r.parts:
            boxes.append(reserved_box(r.robot, outlines_region([part], f"the region reserved by {r.robot!r}"), r.margin))
    return boxes


def standing_discs(standing: list[Standing]) -> list[Capsule]:
    """The obstacles the other robots standing still are, a disc of its margin round each; BadScene for a margin
    below 0 m."""
    if any(s.margin < 0 for s in standing):
        raise BadScene("a standing robot keeps a margin of 0 m or more")
    return [Capsule(f"robot {s.robot}", (s.x, s.y), (s.x, s.y), s.margin) for s in standing]
