"""The optimal base region R* of Theorem 5.1 (thesis Ch. 5; docs/design.md §2.4).

L lies e = e_nav + e_obj inside the support edge, so R(L) = e / (s - p). With c = C~(p*) and
alpha = log_R(L) c, the fuzzy objective is A(l) = R(l)^alpha and
    branch 1 (c >= R(L)):  R* = {l : R(l) > R(L)} ∩ C_c
    branch 2 (c <  R(L)):  R* = {l : R(l)^alpha >= R(L)} ∩ C_c,
each a band |d - r_c| < h around the object (R(l) >= t  <=>  |d - r_c| <= s - t (s - p)) minus the
footprints grown by c * d_max, held to the walls' domain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shapely.geometry.base import BaseGeometry

from services.grounding.cutsets import CutSets
from services.grounding.errors import BadScene
from shared.profile import Layer


@dataclass(frozen=True)
class Region:
    """R* both ways: the polygon and its analytic description (band, cut level, bounding obstacles)."""

    polygon: BaseGeometry
    centre: tuple[float, float]
    band: tuple[float, float]
    cut: float
    bounded_by: list[str]
    RL: float
    alpha: float
    branch: int


def reach_of_margin(e: float, layer: Layer) -> float:
    """R(L) = min(1, e / (s - p)) (eq. 5.9); BadScene unless 0 < e < s - p, where alpha is defined."""
    margin = layer.support - layer.plateau
    if not 0 < e < margin:
        raise BadScene(
            f"e_nav + e_obj = {e:g} m must lie in (0, {margin:g}) m, the support margin s - p of layer {layer.name!r}"
        )
    return e / margin


def optimal_region(cuts: CutSets, c: float, e: float) -> Region:
    """R* for constraint value c = C~(p*) > 0 and error budget e = e_nav + e_obj."""
    layer = cuts.layer
    rl = reach_of_margin(e, layer)
    alpha = math.log(c) / math.log(rl) if c < 1.0 else 0.0
    branch = 1 if c >= rl else 2
    level = rl if branch == 1 else rl ** (1.0 / alpha)
    half = layer.support - level * (layer.support - layer.plateau)
    band = (layer.r_c - half, layer.r_c + half)
    grow = c * cuts.d_max
    return Region(
        polygon=cuts.cut(cuts.within(*band), grow),
        centre=(cuts.ox, cuts.oy),
        band=band,
        cut=c,
        bounded_by=cuts.bounding(band, grow),
        RL=rl,
        alpha=alpha,
        branch=branch,
    )
