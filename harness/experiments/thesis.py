"""The thesis's figures for its three Ch. 6 experiments (Figs. 6.12–6.18), to print beside ours; region bounds
as docs/design.md §2.4 reads them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from shared.geometry import Pose2D


@dataclass(frozen=True)
class RegionBound:
    """The straight side of a thesis region, e.g. x ≥ −2.14: the axis, its sense and the value."""

    axis: Literal["x", "y"]
    sense: Literal["≥", "≤"]
    value: float


@dataclass(frozen=True)
class ThesisExperiment:
    """One experiment: its scenario and object, the thesis's figures, and the numbers of its two pictures (search
    poses and trajectory; region and trajectory)."""

    number: int
    scenario: str
    obj: str
    search_pose: Pose2D
    grounded_pose: Pose2D
    bound: RegionBound
    band: tuple[float, float]
    c: float
    RL: float
    reach_region_s: float
    reach_pose_s: float
    figures: tuple[str, str]


EXPERIMENTS: dict[int, ThesisExperiment] = {
    1: ThesisExperiment(1, "exp1", "MilkBox0", Pose2D(-2.3, 0.159, 0.0), Pose2D(-2.11, 0.2, 0.0),
                        RegionBound("x", "≥", -2.14), (0.76, 0.84), 1.0, 0.71, 10.0, 30.0, ("6.12", "6.13")),
    2: ThesisExperiment(2, "exp2", "MilkBox0", Pose2D(0.43, 0.16, -90.0), Pose2D(0.65, 0.08, -90.0),
                        RegionBound("y", "≤", 0.09), (0.66, 0.73), 1.0, 0.71, 15.0, 30.0, ("6.14", "6.15")),
    3: ThesisExperiment(3, "exp3", "Medicine0", Pose2D(7.8, 2.5, 180.0), Pose2D(7.64, 2.5, 180.0),
                        RegionBound("x", "≤", 7.64), (0.76, 0.84), 1.0, 0.71, 5.0, 25.0, ("6.17", "6.18")),
}
