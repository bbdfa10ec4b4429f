"""Cut sets C_lambda = {l : C~(l) >= lambda} around one object, where they matter: its support ring.

Base locations are further held to the walls' domain (walls.py): the robot's side of the wall outlines,
seen from the object.
"""

from __future__ import annotations

import functools

import shapely
from shapely.geometry.base import BaseGeometry

from services.grounding.obstacles import Obstacles, annulus
from services.grounding.walls import Domain, base_domain
from shared.profile import Layer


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
                 closed: BaseGeometry | None = None) -> None:
        self.ox, self.oy = ox, oy
        self.layer = layer
        self.d_max = layer.r_in
        self.obstacles = obstacles
        self.support = annulus(ox, oy, layer.r_c - layer.support, layer.r_c + layer.support)
        self.clip = self.support.bounds
        self.idx = obstacles.near(self.support, self.d_max + layer.plateau)
        self.gaps = shapely.distance(obstacles.cores[self.idx], self.support) - obstacles.radii[self.idx]
        half = layer.r_c + 2 * layer.support
        self.domain = base_domain(obstacles.walls, robot_xy, (ox, oy), half)
        if closed is not None and not closed.is_empty:
            self.domain = without(self.domain, closed, (ox, oy), half)
        self._excluded: dict[float, BaseGeometry] = {}

    def within(self, r_in: float, r_out: float) -> BaseGeometry:
        """The annulus r_in <= d <= r_out around the object held to the walls' domain."""
        return held_annulus(self.domain, self.ox, self.oy, r_in, r_out)

    def excluded(self, grow: float) -> BaseGeometry:
        """The footprints grown by `grow` metres (C~ < grow / d_max inside), clipped to the support ring's box;
        only those that reach the support ring, the others leave every area inside it alone."""
        if grow not in self._excluded:
            self._excluded[grow] = self.obstacles.grown(self.idx[self.gaps <= grow], grow, self.clip)
        return self._excluded[grow]

    def cut(self, area: BaseGeometry, grow: float) -> BaseGeometry:
        """`area` ∩ C_lambda for lambda = grow / d_max (`area` must lie in the support ring)."""
        if len(self.idx) == 0 or area.is_empty:
            return area
        return area.difference(self.excluded(grow))

    def hiding(self, area: BaseGeometry) -> list[str]:
        """Names of the walls that hide part of `area` from the object."""
        if self.domain is None:
            return []
        return [self.obstacles.names[self.obstacles.first_wall + i] for i, h in self.domain.hiding if h.intersects(area)]

    def bounding(self, band: tuple[float, float], grow: float) -> list[str]:
        """Names of the obstacles whose grown footprints reach into the annulus `band` (in the domain) and of the walls hiding part of it."""
        near = [self.obstacles.names[i] for i in self.obstacles.near(self.within(*band), grow)]
        return near + [name for name in self.hiding(annulus(self.ox, self.oy, *band)) if name not in near]
