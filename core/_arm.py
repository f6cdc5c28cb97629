"""The planar n-link arm of section 2: kinematics, J, J̇, M(θ) and V_cc."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernel
from ._common import wrap_angle
from ._errors import RedundancyError, require

FloatArray = NDArray[np.float64]

REACH_RANGE = (1e-3, 1e4)
"""Smallest and largest reach (total link length) of an arm.

The solver's length tolerances are absolute (1e-6 for the start point, the workspace
margin and the tip's drift over a cycle) while the optimum does not change when the
lengths, R and C are scaled together: the paper's Task 1 scaled by 1e-4..1e4 (reach
7.5e-4..7.5e4) gives the same μ_f to 8 digits; scaled by 1e6 every shot fails the
drift check, and by 1e-6 the margin swallows the workspace.
"""
MASS_RANGE = (1e-50, 1e50)
"""Smallest and largest point mass. The kinetic cost's optimum does not change when
all masses are scaled together (measured: the same μ_f from 1e-150 to 1e100); near
1e±150 products of M(θ) under- or overflow and every shot fails."""
MASS_RATIO = 1e6
"""Largest ratio of the heaviest to the lightest mass (shots fail from 1e12 on)."""
ANGLE_LIMIT = 1e3
"""Largest |θ| accepted as an input joint angle [rad] (about 159 turns): the spacing
of floats near 1e3 rad is ~1e-13 rad, well below the closure tolerance 1e-8."""


def rounded(values: ArrayLike) -> list[float]:
    """Values rounded to 6 decimals for a message (Python's round: no overflow warning)."""
    return [round(float(v), 6) for v in np.asarray(values, dtype=float).reshape(-1)]


def as_finite_vector(values: ArrayLike, name: str, *, length: int | None = None) -> FloatArray:
    """A 1-D float array of finite numbers, or a :class:`RedundancyError` naming ``name``."""
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise RedundancyError(f"{name}: cannot read {values!r} as numbers") from exc
    require(bool(np.all(np.isfinite(arr))), f"{name} must be finite numbers, got {arr.tolist()}")
    if length is not None:
        require(arr.size == length, f"{name} needs {length} values, got {arr.size}")
    return arr


def as_angles(values: ArrayLike, name: str, *, length: int | None = None) -> FloatArray:
    """Joint angles: :func:`as_finite_vector`, each within ±:data:`ANGLE_LIMIT` rad."""
    arr = as_finite_vector(values, name, length=length)
    worst = float(np.max(np.abs(arr), initial=0.0))
    require(
        worst <= ANGLE_LIMIT,
        f"{name} = {arr.tolist()}: joint angles must lie within ±{ANGLE_LIMIT:g} rad, got |θ| = {worst:g} (give them modulo 2π)",
    )
    return arr


@dataclasses.dataclass(frozen=True)
class Arm:
    """A planar arm of n ≥ 3 revolute links with relative joint angles.

    Masses are point masses at each link's distal end (the paper's dynamic model).
    Use :meth:`create` to build one from user input with validation.
    """

    lengths: FloatArray
    """Link lengths l_1..l_n, shape (n,), all > 0."""
    masses: FloatArray
    """Point masses m_1..m_n at the distal link ends, shape (n,), all > 0."""

    @classmethod
    def create(cls, lengths: Sequence[float] | ArrayLike, masses: Sequence[float] | ArrayLike | None = None) -> Arm:
        """Validated arm; ``masses`` defaults to 1 for every link."""
        lengths_arr = as_finite_vector(lengths, "link lengths")
        n = lengths_arr.size
        require(n >= 3, f"a redundant planar arm needs at least 3 links, got {n}")
        require(bool(np.all(lengths_arr > 0)), f"link lengths must be positive, got {lengths_arr.tolist()}")
        total = float(np.sum(lengths_arr))
        low, high = REACH_RANGE
        require(
            low <= total <= high,
            f"the arm's reach (sum of link lengths) is {total:g}, outside [{low:g}, {high:g}] where the solver's "
            "absolute length tolerances hold: scale the lengths, R and C together (the optimum does not change)",
        )
        masses_arr = np.ones(n) if masses is None else as_finite_vector(masses, "masses")
        require(masses_arr.size == n, f"{n} links need {n} masses, got {masses_arr.size}")
        require(bool(np.all(masses_arr > 0)), f"masses must be positive, got {masses_arr.tolist()}")
        light, heavy = float(masses_arr.min()), float(masses_arr.max())
        require(
            MASS_RANGE[0] <= light and heavy <= MASS_RANGE[1],
            f"masses must lie within [{MASS_RANGE[0]:g}, {MASS_RANGE[1]:g}] (scale them together: the optimum "
            f"does not change), got {masses_arr.tolist()}",
        )
        require(
            heavy <= MASS_RATIO * light,
            f"the heaviest mass is {heavy / light:.3g} times the lightest, more than {MASS_RATIO:g}: got {masses_arr.tolist()}",
        )
        lengths_arr.setflags(write=False)
        masses_arr.setflags(write=False)
        return cls(lengths=lengths_arr, masses=masses_arr)

    @property
    def n(self) -> int:
        """Number of links (joints)."""
        return int(self.lengths.size)

    @property
    def reach(self) -> tuple[float, float]:
        """Inner and outer radius of the annular workspace."""
        total = float(self.lengths.sum())
        inner = max(0.0, 2.0 * float(self.lengths.max()) - total)
        return inner, total

    def terms(
        self, theta: ArrayLike, theta_dot: ArrayLike | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """(link ends (n,2), J (2,n), J̇θ̇ (2,), M (n,n), V_cc (n,)) from the compiled kernel."""
        th = np.ascontiguousarray(theta, dtype=float)
        thd = np.zeros(self.n) if theta_dot is None else np.ascontiguousarray(theta_dot, dtype=float)
        return _kernel.arm_terms(th, thd, self.lengths, self.masses)

    def joint_positions(self, theta: ArrayLike) -> FloatArray:
        """Base, joints and tip in the plane, shape (n+1, 2)."""
        return np.vstack([np.zeros((1, 2)), self.terms(theta)[0]])

    def tip(self, theta: ArrayLike) -> FloatArray:
        """End-effector position f(θ), shape (2,)."""
        return self.terms(theta)[0][-1]

    def jacobian(self, theta: ArrayLike) -> FloatArray:
        """J(θ) = ∂f/∂θ, shape (2, n)."""
        return self.terms(theta)[1]

    def jacobian_dot_theta_dot(self, theta: ArrayLike, theta_dot: ArrayLike) -> FloatArray:
        """J̇(θ, θ̇) θ̇, shape (2,)."""
        return self.terms(theta, theta_dot)[2]

    def inertia(self, theta: ArrayLike) -> FloatArray:
        """Inertia matrix M(θ), shape (n, n)."""
        return self.terms(theta)[3]

    def coriolis(self, theta: ArrayLike, theta_dot: ArrayLike) -> FloatArray:
        """V_cc = Ṁθ̇ − ∂/∂θ(½θ̇ᵀMθ̇), shape (n,)."""
        return self.terms(theta, theta_dot)[4]

    def manipulability(self, theta: ArrayLike) -> float:
        """M_m: the product of the singular values of J (section 4)."""
        return float(np.prod(np.linalg.svd(self.jacobian(theta), compute_uv=False)))

    def null_basis(self, theta: ArrayLike) -> FloatArray:
        """Orthonormal basis Z of the null space of J(θ), shape (n, n−2).

        Deterministic convention (independent of LAPACK):
          * n = 3: Z = (J₂ × J₁)/‖J₂ × J₁‖ with J₁, J₂ the rows of J (the
            gives the paper's Z for both start configurations);
          * n ≥ 4: Gram–Schmidt on the columns of the null projector P = I − J⁺J,
            each time taking the remaining column of largest norm (lowest index on
            ties) and keeping its sign; the last basis vector is then flipped if
            needed so that det([J; Zᵀ]) < 0, the orientation the n = 3 rule has.
        """
        J = self.jacobian(theta)
        if self.n == 3:
            z = np.cross(J[1], J[0])
            norm = float(np.linalg.norm(z))
            require(norm > 1e-12, "J(θ) is singular: its null space is not one-dimensional")
            return (z / norm)[:, None]
        P = np.eye(self.n) - np.linalg.pinv(J) @ J
        cols = P.copy()
        basis: list[FloatArray] = []
        for _ in range(self.n - 2):
            norms = np.linalg.norm(cols, axis=0)
            j = int(np.argmax(norms))
            require(norms[j] > 1e-9, "J(θ) is singular: cannot build its null-space basis")
            z = cols[:, j] / norms[j]
            basis.append(z)
            cols = cols - np.outer(z, z @ cols)
        Z = np.stack(basis, axis=1)
        if np.linalg.det(np.vstack([J, Z.T])) > 0:
            Z[:, -1] = -Z[:, -1]
        return Z

    def smallest_singular_value(self, theta: ArrayLike) -> float:
        """σ_min of J(θ); zero at a singular configuration."""
        return float(np.linalg.svd(self.jacobian(theta), compute_uv=False)[-1])

    def two_link_ik(self, head: ArrayLike, target: ArrayLike, *, elbow: str) -> FloatArray:
        """θ with θ_1..θ_{n−2} = ``head`` and the last two joints solved to put the tip on ``target``.

        ``elbow="up"`` takes θ_n < 0 (the paper's branch: the last joint bends
        clockwise, so the elbow sits above the line to the tip), ``"down"`` θ_n > 0.
        """
        require(elbow in ("up", "down"), f"elbow must be 'up' or 'down', got {elbow!r}")
        head_arr = as_angles(head, "θ₁..θₙ₋₂", length=self.n - 2)
        tx, ty = (float(v) for v in as_finite_vector(target, "target", length=2))
        l = self.lengths
        phi = 0.0
        x = y = 0.0
        for k in range(self.n - 2):
            phi += head_arr[k]
            x += l[k] * math.cos(phi)
            y += l[k] * math.sin(phi)
        dx, dy = tx - x, ty - y
        d = math.hypot(dx, dy)
        a, b = float(l[-2]), float(l[-1])
        cos_last = (d * d - a * a - b * b) / (2 * a * b)
        require(
            -1.0 <= cos_last <= 1.0,
            f"with θ₁..θₙ₋₂ = {rounded(head_arr)} the last two links cannot reach the start "
            f"point: it is {d:.6g} away from joint {self.n - 1}, outside [{abs(a - b):.6g}, {a + b:.6g}]",
        )
        last = math.acos(cos_last) * (-1.0 if elbow == "up" else 1.0)
        prev = math.atan2(dy, dx) - math.atan2(b * math.sin(last), a + b * math.cos(last)) - phi
        prev = float(wrap_angle(prev))
        return np.concatenate([head_arr, [prev, last]])
