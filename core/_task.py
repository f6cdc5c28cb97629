"""The cyclic circle task of eq. (24)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._arm import Arm
from ._common import TWO_PI
from ._errors import require

FloatArray = NDArray[np.float64]

RADIUS_FLOOR = 1e-3
"""Smallest R relative to the arm's reach. θ̇ scales with R/reach and the periodicity
error E roughly with its square, so a smaller circle closes to the search tolerance
(E < 1e-8) at any μ: with the paper's arm, R = 1e-4 "converges" at μ₀ = 0 without a
single update, while R = 1e-2 (R/reach = 1.3e-3) takes eight."""


@dataclasses.dataclass(frozen=True)
class CircleTask:
    """x(t) = (−R cos 2πt + C, −R sin 2πt), t ∈ [t₀, t₁] = [0, 1] (eq. 24).

    Counter-clockwise from the start point (C − R, 0), one turn per unit time.
    """

    radius: float
    """Circle radius R (> 0)."""
    center: float
    """x-coordinate C of the circle's centre (the centre is (C, 0))."""

    t0: float = 0.0
    """Initial time t₀."""
    t1: float = 1.0
    """Final time t₁ (the period is t₁ − t₀ = 1)."""

    @classmethod
    def create(cls, radius: float, center: float) -> CircleTask:
        """Validated task (R > 0, finite numbers)."""
        require(math.isfinite(radius) and math.isfinite(center), f"R and C must be finite, got R={radius}, C={center}")
        require(radius > 0, f"the radius R must be positive, got {radius}")
        return cls(radius=float(radius), center=float(center))

    @property
    def start_point(self) -> FloatArray:
        """x(t₀) = (C − R, 0)."""
        return self.position(self.t0)

    def position(self, t: ArrayLike) -> FloatArray:
        """x(t), shape (..., 2)."""
        a = TWO_PI * np.asarray(t, dtype=float)
        return np.stack([-self.radius * np.cos(a) + self.center, -self.radius * np.sin(a)], axis=-1)

    def velocity(self, t: ArrayLike) -> FloatArray:
        """ẋ(t), shape (..., 2)."""
        a = TWO_PI * np.asarray(t, dtype=float)
        w = TWO_PI * self.radius
        return np.stack([w * np.sin(a), -w * np.cos(a)], axis=-1)

    def acceleration(self, t: ArrayLike) -> FloatArray:
        """ẍ(t), shape (..., 2)."""
        a = TWO_PI * np.asarray(t, dtype=float)
        w2 = TWO_PI * TWO_PI * self.radius
        return np.stack([w2 * np.cos(a), w2 * np.sin(a)], axis=-1)

    def distance_range(self) -> tuple[float, float]:
        """Smallest and largest distance of the circle from the arm's base."""
        c, r = abs(self.center), self.radius
        return max(0.0, c - r), c + r

    def first_time_at_distance(self, d: float) -> float:
        """The first t in [t₀, t₁/2] with |x(t)| = d, from |x|² = R² + C² − 2RC cos 2πt."""
        r, c = self.radius, self.center
        if c == 0.0:
            return self.t0
        # In units of max(R, |C|), so that neither tiny nor huge lengths under- or overflow.
        k = max(r, abs(c))
        r, c, d = r / k, c / k, d / k
        cos_a = (r * r + c * c - d * d) / (2.0 * r * c)
        return self.t0 + math.acos(min(1.0, max(-1.0, cos_a))) / TWO_PI

    def check_workspace(self, arm: Arm, *, margin: float = 1e-6) -> None:
        """Raise unless the circle fits the arm: R ≥ :data:`RADIUS_FLOOR` × reach, and the
        whole circle lies inside the arm's annular workspace, ``margin`` away from its edges.

        The message says at which t the circle first leaves the workspace.
        """
        inner, outer = arm.reach
        circle = f"the circle (R={self.radius:g}, C={self.center:g})"
        floor = RADIUS_FLOOR * outer
        require(
            self.radius >= floor,
            f"the radius R={self.radius:g} is below {RADIUS_FLOOR:g} of the arm's reach {outer:g} (R ≥ {floor:g}): "
            "so small a circle meets the closure tolerance at almost any μ",
        )
        near, far = self.distance_range()
        require(
            far < outer,
            f"{circle} leaves the workspace of reach {outer:g}: |x(t)| reaches {outer:g} first at "
            f"t = {self.first_time_at_distance(outer):.4f} (its farthest point is {far:g} from the base)",
        )
        require(
            far < outer - margin,
            f"{circle} comes within {margin:g} of the edge of the workspace (reach {outer:g}): its farthest "
            f"point, at t = {self.first_time_at_distance(far):.4f}, is {far:.9g} from the base",
        )
        require(
            inner == 0.0 or near > inner,
            f"{circle} enters the unreachable disc of radius {inner:g} around the base, "
            f"first at t = {self.first_time_at_distance(inner):.4f}",
        )
        require(
            inner == 0.0 or near > inner + margin,
            f"{circle} comes within {margin:g} of the unreachable disc of radius {inner:g} around the base: "
            f"its nearest point, at t = {self.first_time_at_distance(near):.4f}, is {near:.9g} from the base",
        )
