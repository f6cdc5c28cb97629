"""The tolerance model: every Newton, corrector and acceptance tolerance derives from here.

The shooter integrates eq. (10)/(11) with DOP853 at rtol = atol = τ (the problem's
``integrator_tol``, default :data:`INTEGRATOR_TOL`). Two different errors follow from τ,
and the solver needs both:

1. **The noise floor** of the computed residual e(μ) = θ(t₁) − θ(t₀): how small
   E = Σ|eᵢ| can be made by choosing μ, i.e. how far the computed e(μ) departs from a
   smooth function. Each accepted DOP853 step leaves a local error of order τ in the
   error norm, so the floor grows with the step count N of the shot (which grows with
   |μ|, i.e. with the homotopy class):

       E_floor = C_noise·τ·N + n·‖de/dμ‖·4ε·(1 + |μ|),

   the second term being μ's own round-off carried through the sensitivity ‖de/dμ‖ of
   θ(t₁) to the unknowns. Measured at the catalogued roots (refined to round-off in μ)
   of Task 1 (both costs), R = 1.5/C = 5.5 and R = 1/C = 6.4 (classes −6…+6):
   E/(τN) ≤ 0.0034; :data:`NOISE_PER_STEP` = 0.02 keeps a factor 6 of margin. A
   Newton/corrector accepts E < max(requested tol, E_floor): asking for less than the
   integrator can resolve ends the iteration at the floor instead of failing there.

2. **The true error** of θ(t₁), θ̇(t₁) and r against the exact flow. It is *not* the
   floor: the global error grows along the period (class +6 at R = 1, C = 6.4 computes
   E = 1.5e-10 at τ = 2e-10 while its true E is 5.3e-8). It cannot be bounded a priori
   from τ, so it is *estimated* a posteriori by shooting the same μ again at
   τ·:data:`ESTIMATE_RATIO` (not below :data:`TIGHTEST_TOL`): DOP853's global error is
   close to proportional to τ, so the difference is the error at τ to within the
   (≥ 100× smaller) error of the tighter shot. :func:`error_estimate` returns it, times
   :data:`ESTIMATE_SAFETY`, plus the floor :data:`ESTIMATE_FLOOR` that no tightening
   removes, as the reported ``E_error``/``r_error``.

The accuracies asked for by default (:data:`REQUESTED_E`, :data:`PERIODIC_GOAL`,
:data:`CLOSURE_GOAL`) are defined here too; :mod:`core._search`, :mod:`core._continuation`,
:mod:`core._catalog`, :mod:`core._periodic` and :mod:`core._optimum` take them from here.

A solve whose estimated true error exceeds what it must deliver tightens the
integrator for that solve: :meth:`ToleranceModel.tightened` picks
τ' = τ·(goal/error)·:data:`TIGHTEN_MARGIN` (error ∝ τ), clipped to [TIGHTEST_TOL, τ].
Likewise a corrector whose Newton iteration stalls above its accepted E (the computed δ(μ)
noisier than E_floor says, :data:`STALL_RATIO`, :data:`STALL_ITERATIONS`) repeats that solve
at τ/:data:`STALL_TIGHTENING` instead of failing; stalled at TIGHTEST_TOL, the E it reached is the
measured floor, accepted up to :data:`STALLED_E_LIMIT` and reported as the point's accepted E.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._kernel import DEFAULT_TOL

if TYPE_CHECKING:
    from ._problem import Problem

FloatArray = NDArray[np.float64]

INTEGRATOR_TOL: float = DEFAULT_TOL
"""Default rtol = atol of the compiled DOP853 (:data:`core._kernel.DEFAULT_TOL`)."""
TIGHTEST_TOL = 1e-13
"""Tightest rtol = atol any solve uses (DOP853 in float64 gains nothing below this)."""
NOISE_PER_STEP = 0.02
"""C_noise: the noise floor of E per DOP853 step, in units of τ (measured ≤ 0.0034)."""
ESTIMATE_RATIO = 1e-3
"""The error estimate's second shot runs at τ·ESTIMATE_RATIO (clipped at TIGHTEST_TOL)."""
ESTIMATE_SAFETY = 2.0
"""Factor on the measured difference reported as the error estimate."""
ESTIMATE_FLOOR = 1e-10
"""Added to the estimated error of θ(t₁) and θ̇(t₁) (and, times 1 + |r|/100, of r): below τ ≈ 1e-12 the
kernel and solve_ivp (rtol = atol = 1e-14) still differ by up to 8e-11 in θ(t₁) (R = 1, C = 6.4), an error
that does not scale with τ, so the difference of two shots cannot see it."""
STALL_RATIO = 0.9
"""A corrector iteration whose E is above this fraction of the best so far has not progressed (Newton slowed to
linear convergence at a fold still halves E each iteration: that is progress, not a stall)."""
STALL_ITERATIONS = 2
"""Iterations in a row without progress after which a corrector has stalled on the integrator's noise."""
STALL_E = 1e-6
"""Only an iteration this close to a root can be stalled on noise (further out it is Newton that fails)."""
STALL_TIGHTENING = 10.0
"""A stalled corrector retries at τ/STALL_TIGHTENING: its δ(μ) is noisier than E_floor allows (measured: a disc
potential at ρ = 50 stalls at E/(τN) ≈ 0.07, against NOISE_PER_STEP = 0.02)."""
BRANCH_JUMP = 1.0
"""A continuation step is on its branch when r changes as its slope says: |Δr − h(r'₀ + r'₁)/2| (the trapezoid rule
on dr/ds, known at every point from the velocity mismatch) ≤ BRANCH_JUMP·|h|(max|r'| + |r'₁ − r'₀|). Measured over
every class round the fiber at 32 steps (Task 1 from both paper starts, R = 1.5/C = 5.5, C = 6.4, l = (2, 2, 2)/R = 0.8
/C = 4, both costs): at most 0.44; steps that land on another solution of the same class (a disc potential at
ρ = 1…50) give 1.4…970."""
MU_JUMP = 1.0
"""The same test on μ_f with its slope dμ/ds = −(∂δ/∂s)/(∂δ/∂μ) (known at every point from one more shot):
|Δμ − h(μ'₀ + μ'₁)/2| ≤ MU_JUMP·|h|(max|μ'| + |μ'₁ − μ'₀|). It sees a step over an S-bend of the branch (two folds
close together: the step lands on the third sheet, where r has barely changed): kinetic cost, R = 1.5, C = 5.5, class
+1, s = 0.479 → 0.522, ratio 5.7. Measured on the tasks of BRANCH_JUMP at 32 and 72 steps: ≤ 0.87, except three
steps (≤ 2.8) across which μ(s) turns twice; those are halved and then pass (the miss falls as h³, the bound as h)."""
FOLD_NEAR = 0.2
"""A continuation point is near a fold when its |dδ/dμ| is below this fraction of the median along its path."""
NEAR_FOLD_JUMP = 0.5
"""The branch test's bound from a point near a fold, as a fraction of BRANCH_JUMP: there the other solution of the
fold is close, and a step across the fold onto another solution of the class was measured at 0.83 (kinetic cost,
R = 1.5, C = 5.5, class −1, s = 3.653 → 3.702, r 214.13 → 211.17 with slopes +27.4 and −21.3)."""
TIGHTEN_MARGIN = 0.1
"""A tightened solve aims its estimated true error at this fraction of its goal."""
EPS = float(np.finfo(float).eps)

# The accuracies asked for by default; every module takes its default from here.
REQUESTED_E = 1e-10
"""E = Σ|θ(t₁) − θ(t₀)| a search, corrector or catalogued root is asked for (raised to E_floor where higher)."""
PERIODIC_GOAL = 1e-9
"""E, velocity mismatch and their estimated true errors the direct periodic solve delivers."""
TRACK_E = 1e-8
"""E every point of a ``track`` reaches. Measured on Task 1 (A/B start, classes −2…+2, both costs): at the
catalog's roots the integrator (τ = 2e-10) reports E = 8e-12…1e-10 and an rtol-1e-13 integration of the same μ
gives E = 1e-11…1.7e-9, so 1e-8 is reachable by the tracker's Newton with room to spare, and a point that meets
it is periodic to ≲ 1.2e-8 in truth, not only in the integrator's view."""
STALLED_E_LIMIT = TRACK_E
"""At the tightest τ a stalled corrector's best E is the floor measured there, accepted up to this (the closure a
tracked point is held to)."""
CLOSURE_GOAL = 1e-8
"""‖θ(5t₁) − θ₀*‖, ‖θ̇(5t₁) − θ̇₀*‖ an optimum is re-solved for (where its Floquet multipliers allow)."""


@dataclasses.dataclass(frozen=True)
class ToleranceModel:
    """The accuracy one solve works to, derived from its integrator tolerance."""

    integrator: float = INTEGRATOR_TOL
    """τ: rtol = atol of DOP853."""
    noise_per_step: float = NOISE_PER_STEP
    """C_noise of the floor E_floor = C_noise·τ·N + …"""

    def floor(self, steps: float, sensitivity: float = 0.0, mu_scale: float = 0.0, n: int = 3) -> float:
        """E_floor: the smallest E = Σ|eᵢ| a Newton iteration can be expected to reach.

        Args:
            steps: DOP853 steps of the shot (N).
            sensitivity: ‖de/dμ‖ (or the norm of the shooting map's Jacobian).
            mu_scale: |μ| (the size of the unknowns).
            n: Number of joints (terms of E).
        """
        return self.noise_per_step * self.integrator * max(float(steps), 1.0) + n * abs(sensitivity) * 4 * EPS * (
            1.0 + abs(mu_scale)
        )

    def accept(self, requested: float, steps: float, sensitivity: float = 0.0, mu_scale: float = 0.0) -> float:
        """The E a solve accepts: the requested tolerance, raised to the noise floor if that is higher."""
        return max(float(requested), self.floor(steps, sensitivity, mu_scale))

    def tightened(self, goal: float, error: float) -> float:
        """τ' for a re-solve whose estimated true error should fall below ``goal`` (error ∝ τ).

        ``error`` is an :func:`error_estimate` value; its floor :data:`ESTIMATE_FLOOR`,
        which tightening cannot remove, is taken off first.
        """
        error -= ESTIMATE_FLOOR
        if not math.isfinite(error) or error <= 0.0:
            return self.integrator
        target = self.integrator * TIGHTEN_MARGIN * goal / error
        return float(min(self.integrator, max(TIGHTEST_TOL, target)))


def stall_retries(problem: Problem) -> Iterator[Problem]:
    """Where a solve stalled on the integrator's noise is repeated: ``problem`` at τ/:data:`STALL_TIGHTENING`,
    τ/STALL_TIGHTENING², …, the last at :data:`TIGHTEST_TOL` (none if τ is there already).

    The one rule of the continuation's correctors and of the fixed-start solve of ``optimize-start``: a
    solve that stalls with E below :data:`STALL_E` but above its goal takes the next problem and tries again.
    """
    while problem.integrator_tol > TIGHTEST_TOL:
        problem = problem.with_integrator_tol(problem.integrator_tol / STALL_TIGHTENING)
        yield problem


def model(problem: Problem) -> ToleranceModel:
    """The tolerance model of ``problem``'s integrator."""
    return ToleranceModel(integrator=problem.integrator_tol)


def floor_of(problem: Problem, steps: float, sensitivity: float = 0.0, mu_scale: float = 0.0) -> float:
    """E_floor of a shot of ``problem`` with ``steps`` DOP853 steps (see :meth:`ToleranceModel.floor`)."""
    return model(problem).floor(steps, sensitivity, mu_scale, problem.arm.n)


def accepted(problem: Problem, requested: float, steps: float, sensitivity: float = 0.0, mu_scale: float = 0.0) -> float:
    """The E a solve on ``problem`` accepts: max(requested, E_floor) (see :meth:`ToleranceModel.accept`)."""
    return max(float(requested), floor_of(problem, steps, sensitivity, mu_scale))


@dataclasses.dataclass(frozen=True)
class ErrorEstimate:
    """A posteriori error of one or more shots: the same μ shot again at a much tighter tolerance."""

    theta1: FloatArray
    """Σᵢ|Δθᵢ(t₁)| per shot (plus the floor): bounds |E − E_true|, shape (N,)."""
    theta_dot1: FloatArray
    """‖Δθ̇(t₁)‖ per shot: bounds the error of the velocity mismatch, shape (N,)."""
    r: FloatArray
    """|Δr| per shot, shape (N,)."""
    tight_tol: float
    """The tolerance of the better shots (``tight_*``)."""
    tight_E: FloatArray
    """E of the comparison shots (the better value), shape (N,)."""
    tight_velocity_mismatch: FloatArray
    """Velocity mismatch of the comparison shots, shape (N,)."""
    tight_r: FloatArray
    """r of the comparison shots, shape (N,)."""


def error_estimate(problem: Problem, mus: ArrayLike, *, base: object | None = None) -> ErrorEstimate:
    """Error of the shots of ``mus`` at ``problem``'s tolerance, from shots at τ·ESTIMATE_RATIO.

    Args:
        problem: The problem (its ``integrator_tol`` is the τ being assessed).
        mus: μ values, shape (N, n−2) (or (N,) for 3 links).
        base: The :class:`core._shoot.Shots` of ``mus`` at τ if already computed.

    Returns:
        The differences times :data:`ESTIMATE_SAFETY` (NaN where a shot failed).
    """
    from ._shoot import Shots, shoot_many

    here = base if isinstance(base, Shots) else shoot_many(problem, mus)
    tau = problem.integrator_tol
    tight_tol = max(TIGHTEST_TOL, tau * ESTIMATE_RATIO)
    if tight_tol <= 0.01 * tau:
        tight = shoot_many(problem.with_integrator_tol(tight_tol), here.mu)
        scale, ref = ESTIMATE_SAFETY, tight
    else:  # τ is already (nearly) the tightest: the difference to a 100× looser shot, scaled back (error ∝ τ)
        tight = here
        ref = shoot_many(problem.with_integrator_tol(100.0 * tau), here.mu)
        scale = ESTIMATE_SAFETY / 99.0
    return ErrorEstimate(
        theta1=scale * np.abs(here.theta1 - ref.theta1).sum(axis=1) + ESTIMATE_FLOOR,
        theta_dot1=scale * np.linalg.norm(here.theta_dot1 - ref.theta_dot1, axis=1) + ESTIMATE_FLOOR,
        r=scale * np.abs(here.r - ref.r) + ESTIMATE_FLOOR * (1.0 + np.abs(here.r) / 100.0),
        tight_tol=float(tight_tol),
        tight_E=tight.E,
        tight_velocity_mismatch=tight.velocity_mismatch,
        tight_r=tight.r,
    )
