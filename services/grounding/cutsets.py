"""Cut sets C_lambda = {l : C~(l) >= lambda} around one object, where they matter: its support ring.

Base locations are further held to the walls' domain (walls.py): the robot's side of the wall outlines,
seen from the object.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from services.grounding.obstacles import Growth, Obstacles, annulus
from services.grounding.walls import Domain, base_domain
from shared.profile import Layer

BRACKET_SAMPLES = 180


class RingSamples:
    """D, the clearance from the near obstacles, sampled on three circles of a ring (r_in, r_c, r_out; BRACKET_SAMPLES
    each): what depends on the ring and the obstacles only, so grasp types with the same ring share it."""

    def __init__(self, ox: float, oy: float, layer: Layer, obstacles: Obstacles, idx: np.ndarray) -> None:
        radii = np.array([layer.r_in, layer.r_c, layer.r_out])
        self.xs = ox + np.outer(radii, _COS).ravel()
        self.ys = oy + np.outer(radii, _SIN).ravel()
        self.bearings_deg = np.tile(_DEGREES, len(radii))
        """Each sample's bearing from the object."""
        self.on_middle_circle = slice(BRACKET_SAMPLES, 2 * BRACKET_SAMPLES)
        """The samples on r_c: those on r_in and r_out lie in the hole or on the edge of the ring's polygon (annulus)."""
        self.gap = math.hypot(math.pi * layer.r_out / BRACKET_SAMPLES, layer.plateau / 2)
        """Half the sample spacing diagonally: D is 1-Lipschitz, so the best sample is within it of the best D."""
        self._obstacles, self._idx = obstacles, idx

    @functools.cached_property
    def clear(self) -> np.ndarray:
        """D at each sample."""
        return self._obstacles.clearances(self.xs, self.ys, self._idx)

    def best_in(self, domain: Domain | None, keep: np.ndarray | None = None) -> float:
        """The largest D of the samples in `domain` (all if None) and, if given, where `keep` is True; 0 if none."""
        seen = np.ones(len(self.xs), dtype=bool) if domain is None else shapely.intersects_xy(domain.area, self.xs, self.ys)
        if keep is not None:
            seen &= keep
        return float(self.clear[seen].max()) if seen.any() else 0.0


class RingNear:
    """What one object's ring determines among the obstacles whatever bearings clutter closes: the support ring, the
    obstacles near it, their gaps to it, D sampled on the ring, the walls' domain and the footprints ready to grow.
    Grasp types with the same ring share one; a type's own CutSets adds its closed bearings."""

    def __init__(self, ox: float, oy: float, layer: Layer, obstacles: Obstacles, robot_xy: tuple[float, float]) -> None:
        self.support = annulus(ox, oy, layer.r_c - layer.support, layer.r_c + layer.support)
        self.idx = obstacles.near(self.support, layer.r_in + layer.plateau)
        self.gaps = shapely.distance(obstacles.cores[self.idx], self.support) - obstacles.radii[self.idx]
        self.samples = RingSamples(ox, oy, layer, obstacles, self.idx)
        self.half = layer.r_c + 2 * layer.support
        """Half the size of the box around the object that base locations are held to."""
        self.domain = base_domain(obstacles.walls, robot_xy, (ox, oy), self.half)
        self.obstacles = obstacles

    @functools.cached_property
    def growth(self) -> Growth:
        """The near obstacles' footprints ready to be grown."""
        return self.obstacles.growth(self.idx)


_ANGLES = np.linspace(0.0, 2 * math.pi, BRACKET_SAMPLES, endpoint=False)
_COS, _SIN = np.cos(_ANGLES), np.sin(_ANGLES)
_DEGREES = np.degrees(_ANGLES)


@functools.lru_cache(maxsize=1024)
def held_annulus(domain: Domain | None, cx: float, cy: float, r_in: float, r_out: float) -> BaseGeometry:
    """The annulus r_in <= d <= r_out around (cx, cy) held to the walls' domain (cached per domain object)."""
    area = annulus(cx, cy, r_in, r_out)
    return area if domain is None else area.intersection(domain.area)


def without(domain: Domain | None, closed: BaseGeometry, obj: tuple[float, float], half: float) -> Domain:
    """The domain (the whole box of half-size `half` around the object if None) less the `closed` wedges, where
    clutter blocks every grasp type (clutter.py); its new edges are rays from the object, like the walls' shadows."""
    ox, oy = obj
    area = shapely.box(ox - half, oy - half, ox + half, oy + half) if domain is None else domain.area
    left = area.difference(closed)
    shapely.prepare(left)
    return Domain(left, [] if domain is None else domain.hiding)


class CutSets:
    """The obstacles near one object's support ring, the walls' domain and grown footprints, each level computed once."""

    def __init__(self, ox: float, oy: float, layer: Layer, obstacles: Obstacles, robot_xy: tuple[float, float],
                 closed: BaseGeometry | None = None, near: RingNear | None = None) -> None:
        """`near`, if given, is the RingNear of the same object, ring, obstacles and robot (shared with other grasp types):
        what depends only on those is taken from it, not computed again."""
        self.ox, self.oy = ox, oy
        self.layer = layer
        self.d_max = layer.r_in
        self.obstacles = obstacles
        self.near = RingNear(ox, oy, layer, obstacles, robot_xy) if near is None else near
        self.support, self.idx, self.gaps, self.samples = self.near.support, self.near.idx, self.near.gaps, self.near.samples
        self.clip = self.support.bounds
        self.domain = self.near.domain
        if closed is not None and not closed.is_empty:
            self.domain = without(self.domain, closed, (ox, oy), self.near.half)
        self._excluded: dict[float, BaseGeometry] = {}

    @property
    def growth(self) -> Growth:
        """The near obstacles' footprints ready to be grown (shared by the grasp types of the ring)."""
        return self.near.growth

    @functools.cached_property
    def ring_clearance(self) -> tuple[float, float, float]:
        """D sampled on the ring (RingSamples): its best in the walls' domain, its best anywhere and the samples' gap,
        within which the best sample is of the best D on the ring."""
        return self.samples.best_in(self.domain), float(self.samples.clear.max()), self.samples.gap

    def within(self, r_in: float, r_out: float) -> BaseGeometry:
        """The annulus r_in <= d <= r_out around the object held to the walls' domain."""
        return held_annulus(self.domain, self.ox, self.oy, r_in, r_out)

    def excluded(self, grow: float) -> BaseGeometry:
        """The footprints grown by `grow` metres (C~ < grow / d_max inside), clipped to the support ring's box;
        only those that reach the support ring, the others leave every area inside it alone."""
        if grow not in self._excluded:
            self._excluded[grow] = self.growth.grown(grow, self.clip, self.gaps <= grow)
        return self._excluded[grow]

    def cut(self, area: BaseGeometry, grow: float) -> BaseGeometry:
        """`area` ∩ C_lambda for lambda = grow / d_max (`area` must lie in the support ring)."""
        if len(self.idx) == 0 or area.is_empty:
            return area
        return area.difference(self.excluded(grow))

    def cut_inside(self, area: BaseGeometry, grow: float) -> BaseGeometry:
        """`area` ∩ C_lambda for lambda = grow / d_max, the footprints grown only within the bounding box of `area` (which
        must lie in the support ring): for a small area, fewer and smaller polygons than excluded() keeps."""
        if len(self.idx) == 0 or area.is_empty:
            return area
        return area.difference(self.growth.grown(grow, area.bounds, self.gaps <= grow))

    def hiding(self, area: BaseGeometry) -> list[str]:
        """Names of the walls that hide part of `area` from the object."""
        if self.domain is None:
            return []
        return [self.obstacles.names[self.obstacles.first_wall + i] for i, h in self.domain.hiding if h.intersects(area)]

    def bounding(self, band: tuple[float, float], grow: float) -> list[str]:
        """Names of the obstacles whose grown footprints reach into the annulus `band` (in the domain) and of the walls hiding part of it."""
        near = [self.obstacles.names[i] for i in self.obstacles.near(self.within(*band), grow)]
        return near + [name for name in self.hiding(annulus(self.ox, self.oy, *band)) if name not in near]
