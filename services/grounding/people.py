"""People as adaptive fuzzy constraints (the thesis's future work, §7.2.1): a person is an obstacle whose
footprint grows along their velocity with the time until the robot arrives, so the base is not sent where
they will be. The footprint is the capsule the person may sweep in that time, their radius plus the
clearance navigation keeps from people; its fuzzy constraint then rises over d_max from that edge like any
obstacle's (thesis eq. 4.6).
"""

from __future__ import annotations

from collections.abc import Sequence

from services.grounding.obstacles import Capsule
from shared.messages.grounding import Person

CLEARANCE = 0.5
"""What navigation keeps between the base and a person (m)."""
HORIZON_CAP_S = 10.0
"""No prediction further ahead than this: people change their minds."""


def person_capsules(people: Sequence[Person], arrive_s: float) -> list[Capsule]:
    """Each person's footprint for a robot arriving in `arrive_s` seconds: from where they are to where their
    velocity takes them by then (at most HORIZON_CAP_S ahead), widened by their radius and CLEARANCE."""
    t = min(max(0.0, arrive_s), HORIZON_CAP_S)
    out = []
    for k, person in enumerate(people):
        ahead = (person.x + person.vx * t, person.y + person.vy * t)
        out.append(Capsule(person.name or f"person{k}", (person.x, person.y), ahead, person.r + CLEARANCE))
    return out

