"""The paper's example, in one place: the 3R arm, Task 1 and the printed starts.

The paper ("A study on the optimal redundancy resolution of a kinematically redundant
manipulator") prints Task 1 (eq. 24: R = 1, C = 6, t ∈ [0, 1]) and the rounded start
configurations, but not the link lengths, the masses or the exact starts. These were
inferred from its own numbers and check against them (``redundancy-lab reproduce``):

- link lengths l = (3, 2.5, 2): both printed starts put the tip on (C − R, 0) = (5, 0),
  and the printed manipulability M_m and null vector Z come out to their digits;
- point masses m = (1, 1, 1) at each link's distal end (the kinetic-energy case);
- the exact starts are θ₁ = π/4 (solutions A, B) and θ₁ = −0.15π (solutions C, D), with
  θ₂, θ₃ from the two-link inverse kinematics on the elbow branch θ₃ < 0 ("up");
  the printed, rounded θ(t₀) miss the start point by about 1e-4.
"""

from __future__ import annotations

import dataclasses
import math

from ._arm import Arm
from ._task import CircleTask


@dataclasses.dataclass(frozen=True)
class PaperExample:
    """The arm, task and starts of the paper's numerical examples (section 4)."""

    lengths: tuple[float, ...] = (3.0, 2.5, 2.0)
    """Link lengths l₁, l₂, l₃ (inferred: see the module docstring)."""
    masses: tuple[float, ...] = (1.0, 1.0, 1.0)
    """Point masses at the distal end of each link (the kinetic-energy case)."""
    radius: float = 1.0
    """R of Task 1 (eq. 24)."""
    center: float = 6.0
    """C of Task 1 (eq. 24); the circle is centred on (C, 0)."""
    theta1_ab: float = math.pi / 4
    """θ₁ [rad] of the start of solutions A and B (printed θ(t₀) = (0.7854, −0.8488, −1.3143))."""
    theta1_cd: float = -0.15 * math.pi
    """θ₁ [rad] of the start of solutions C and D (printed θ(t₀) = (−0.47124, 1.7875, −1.8734))."""
    elbow: str = "up"
    """Elbow branch of both starts: θ₃ < 0."""
    printed_theta0_ab: tuple[float, float, float] = (0.7854, -0.8488, -1.3143)
    """θ(t₀) of A and B as printed (rounded)."""
    printed_theta0_cd: tuple[float, float, float] = (-0.47124, 1.7875, -1.8734)
    """θ(t₀) of C and D as printed (rounded)."""

    def arm(self) -> Arm:
        """The paper's 3R arm with its point masses."""
        return Arm.create(self.lengths, self.masses)

    def task(self) -> CircleTask:
        """Task 1."""
        return CircleTask.create(self.radius, self.center)


PAPER = PaperExample()
"""The paper's example (section 4): ``PAPER.arm()``, ``PAPER.task()``, ``PAPER.theta1_ab``, …"""
