"""Small things shared across the solver: the angle wrap and the units of the cost r."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * math.pi

COST_UNITS: dict[str, str] = {
    "velocity": "rad²/s",
    "kinetic": "mass·length²/s",
    "weighted": "W·rad²/s",
}
"""Unit of r = ∫p dt (eq. 1) per cost, with lengths and masses in the arm's own units."""


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Angles (radians, any shape) wrapped into the half-open interval [−π, π)."""
    return (np.asarray(a, dtype=float) + math.pi) % TWO_PI - math.pi


def cost_unit(cost: str) -> str:
    """Unit of the cost r for a cost name (one of ``COSTS``)."""
    return COST_UNITS[cost]
