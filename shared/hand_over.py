"""Where a robot stands to hand over to the user, one area for the live coordinator and the fleet bench alike."""

from __future__ import annotations

HAND_OVER_RADIUS = 0.8
"""The hand-over area: a base centre within this of the user's place (m). The simulator hands the tray over within
1 m of the place (services/sim/simulation.py DELIVER_RANGE); 0.2 m inside that leaves room for the base's
execution error. Across, 1.6 m holds two bases a fleet margin apart (two radii and the clearance, 0.95 m for two
Care-O-bots; shared/fleet_margin.py), so two robots can hand over at once, on either side of the user."""
