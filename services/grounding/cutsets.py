"""Cut sets C_lambda = {l : C~(l) >= lambda} around one object, where they matter: its support ring."""

from __future__ import annotations

from shapely.geometry.base import BaseGeometry

from services.grounding.obstacles import Obstacles, annulus
from services.grounding.profile import Layer


class CutSets:
    """The obstacles near one object's support ring and their grown footprints, each level computed once."""

    def __init__(self, ox: float, oy: float, layer: Layer, obstacles: Obstacles) -> None:
        self.ox, self.oy = ox, oy
        self.layer = layer
        self.d_max = layer.r_in
        self.obstacles = obstacles
        self.support = annulus(ox, oy, layer.r_c - layer.support, layer.r_c + layer.support)
        self.clip = self.support.bounds
        self.idx = obstacles.near(self.support, self.d_max + layer.plateau)
        self._excluded: dict[float, BaseGeometry] = {}

    def excluded(self, grow: float) -> BaseGeometry:
        """The footprints grown by `grow` metres (C~ < grow / d_max inside), clipped to the support ring's box."""
        if grow not in self._excluded:
            self._excluded[grow] = self.obstacles.grown(self.idx, grow, self.clip)
        return self._excluded[grow]

    def cut(self, area: BaseGeometry, grow: float) -> BaseGeometry:
        """`area` ∩ C_lambda for lambda = grow / d_max (`area` must lie in the support ring)."""
        if len(self.idx) == 0 or area.is_empty:
            return area
        return area.difference(self.excluded(grow))

    def bounding(self, area: BaseGeometry, grow: float) -> list[str]:
        """Names of the obstacles whose grown footprints reach into `area`."""
        return [self.obstacles.names[i] for i in self.obstacles.near(area, grow)]
