"""Small things shared across the solver: the angle wrap and the units of the cost r."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import require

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


def curve_tangent(
    d_x: float,
    d_mu: float,
    previous: NDArray[np.float64] | None,
    *,
    at: str,
    toward: float = 1.0,
    scales: tuple[float, float] = (1.0, 1.0),
) -> NDArray[np.float64]:
    """Unit tangent of a solution curve δ(x, μ) = 0 in (x, μ) scaled by ``scales`` (⟂ ∇δ), shape (2,).

    Oriented like ``previous``, or without one so that x moves the way ``toward``'s sign says; ``at`` names the point
    for the error message. Pseudo-arclength
    continuation in (s, μ) (:mod:`core._continuation`) and in (parameter, μ) (:mod:`core._track`) both step along it.

    Raises:
        RedundancyError: If ∇δ = 0 (the curve is singular there).
    """
    t = np.array([d_mu * scales[1], -d_x * scales[0]])
    norm = float(np.linalg.norm(t))
    require(norm > 0.0, f"∇δ = 0 at {at}: the branch is singular there")
    t /= norm
    sign = float(t @ previous) if previous is not None else float(t[0]) * toward
    return -t if sign < 0.0 else t


def cost_unit(cost: str) -> str:
    """Unit of the cost r for a cost name (one of ``COSTS``)."""
    return COST_UNITS[cost]
