"""Mass and friction of the objects a fetch handles, by ontology class, and of the gripper's finger pads.

The thesis's objects are the milk box of experiments 1 and 2 and the medicine box of experiment 3 (thesis
6.2); the others stand in the Salford house map. The thesis gives no masses: these are typical of the real
objects (a full 1 l carton, a blister pack box, a 0.5 l plastic bottle, a mug, a paperback). Bullet
multiplies the two bodies' friction coefficients at a contact, so a pad of 1.0 leaves the object's own.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Mass (kg) and Coulomb friction coefficient of an object's surface."""

    mass: float
    friction: float


OBJECTS: dict[str, Material] = {
    "MilkBox": Material(1.05, 0.6),
    "Medicine": Material(0.06, 0.5),
    "Bottle": Material(0.55, 0.35),
    "Cup": Material(0.30, 0.5),
    "Book": Material(0.45, 0.6),
}
DEFAULT = Material(0.3, 0.5)
"""An object of a class not in the table."""
FINGER_PAD_FRICTION = 1.0
PAD_SPIN = 0.02
"""Torsional friction of a pad (Bullet's spinning friction, m): its area resists the object turning about the
closing axis, which a point contact would not."""
SURFACE_FRICTION = 0.5
"""Furniture tops (wood, laminate)."""


def material(cls: str) -> Material:
    """The material of an object class (DEFAULT for an unknown class)."""
    return OBJECTS.get(cls, DEFAULT)
