"""How far apart a fleet keeps its robots: the bases' footprint radii come from their profiles (shared/profiles/),
the clearance kept between two bodies is the fleet's one constant."""

from __future__ import annotations

from shared.profile import RobotProfile

ROBOT_CLEARANCE = 0.35
"""The gap a fleet keeps between two robots' bodies, edge to edge (m): the near-miss distance and the simulator's
execution noise; its drives yield to keep it, groundings keep it between where two robots may stand."""


def margin(a: RobotProfile, b: RobotProfile) -> float:
    """How far robot a's base centre keeps from anywhere robot b's base centre may be: both footprint radii and the
    clearance between the bodies."""
    return a.base_radius + b.base_radius + ROBOT_CLEARANCE
