"""The integrand p of eq. (6): p = ½θ̇ᵀM(θ)θ̇ + ρ g(θ), described once for every command.

Three metrics M (the ``kind``):

* ``velocity``: M = I, p = ½‖θ̇‖² (eq. 11);
* ``weighted``: M = W, a constant symmetric positive definite matrix ("the weighted
  norm of joint velocity"); a diagonal W from per-joint weights, or a full matrix
  (a 4R arm with its end-effector orientation held fixed reduces to a 3R arm with
  W = I + 𝟙𝟙ᵀ);
* ``kinetic``: M(θ) the inertia of point masses at the link ends (eq. 10).

and three potentials g (the ``potential``; the term is ρ g, ρ any real number):

* ``none``: g = 0;
* ``manipulability``: g(θ) = w(θ) = √det(J(θ)J(θ)ᵀ), the measure of manipulability
  (ρ < 0 rewards it);
* ``obstacles``: discs (cₓ, c_y, R) in the plane, and

      g(θ) = Σ_discs Σ_links φ(d),   φ(d) = (1 − d/s)⁵ for d < s, 0 for d ≥ s,

  with d = |q − c| − R the clearance of the link's point q nearest the disc centre
  c and s the range of the potential (:data:`OBSTACLE_RANGE` × the arm's reach).
  For the link from joint a to joint b (vector r = b − a, length l),
  q = a + σ(u) r with u = (c − a)·r / l², and σ a C⁴ smoothing of the clamp of u to
  [0, 1]: σ(u) = u on [δ, 1 − δ], 0 below −δ, 1 above 1 + δ, and in between
  σ(u) = 2δ(7x⁵ − 14x⁶ + 10x⁷ − 2.5x⁸), x = (u + δ)/(2δ) (so σ' is the C³
  smoothstep 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷), mirrored at the far end,
  σ(u) = 1 − σ(1 − u); δ = :data:`SEGMENT_BLEND`. So d is the exact
  segment-to-disc clearance except within δ·l of the link ends, where it reads at
  most 0.14·δ·l high; g is C⁴ wherever no link passes through a disc centre
  itself; φ = 1 on the disc's rim, grows as (1 + |d|/s)⁵ inside it and vanishes
  (with four derivatives) a distance s outside. (C⁴ rather than C²: the
  eighth-order integrator loses accuracy where a lower derivative jumps.)

The Euler–Lagrange equation of r = ∫p dt is Mθ̈ + V_cc − ρ g_θ = Jᵀλ with
Jθ̈ = ẍ − J̇θ̇, i.e. eq. (9)/(10): θ̈ = J_M⁺(ẍ − J̇θ̇) − (I − J_M⁺J)M⁻¹(V_cc − ρ g_θ),
V_cc = 0 for a constant M.

Large ρ and obstacles (measured on Task 1, start θ₁ = π/4; ``tests/test_cost.py``): in
these equations ρg acts like a potential energy −ρg, but they are the stationarity
conditions of r, and the cheapest periodic solution avoids a disc where the geometry
lets it. A small disc (2.845, 0.95, 0.12) that solution A's elbow sweeps through: at
ρ = 50 the cheapest solution of the catalog (μ in [−M_m, M_m]) keeps every link point
0.117 outside it. A disc on the path joint one must take cannot be avoided at any ρ:
for (3, 1, 0.3), joint one is inside it for θ₁ in [13.7°, 23.1°] whatever the other
joints do, and at t = 1/2 (tip at (7, 0)) every configuration with θ₁ above that band
meets it, so θ₁(t), continuous from 45°, crosses it on every path from that start.
"""

from __future__ import annotations

import dataclasses
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import require

FloatArray = NDArray[np.float64]
CostKind = Literal["velocity", "weighted", "kinetic"]
COST_KINDS: tuple[str, ...] = get_args(CostKind)
Potential = Literal["none", "manipulability", "obstacles"]
POTENTIALS: tuple[str, ...] = get_args(Potential)

KIND_CODES = {"velocity": 0, "kinetic": 1, "weighted": 2}
"""The kernel's integer code of each metric."""
POTENTIAL_CODES = {"none": 0, "manipulability": 1, "obstacles": 2}
"""The kernel's integer code of each potential."""

OBSTACLE_RANGE = 0.1
"""Range s of the obstacle potential as a fraction of the arm's reach l₁ + … + lₙ
(0.75 for the paper's arm): φ(d) vanishes at clearance d ≥ s."""
SEGMENT_BLEND = 0.05
"""δ of the smoothed clamp σ (fraction of a link) in the obstacle potential."""
POTENTIAL_TOLERANCE = 1e-11
"""Default rtol = atol of the compiled DOP853 (a Problem's ``integrator_tol``) when the
cost has the obstacle potential (core._tolerance.INTEGRATOR_TOL = 2e-10 otherwise; the
smooth manipulability term agrees with the oracle to < 1e-8 at 2e-10). g_θ of the
obstacle potential turns on and off as links enter and leave a disc's range, which DOP853's error estimate under-reads at 2e-10:
θ(t₁) was 6e-8 off the solve_ivp oracle at μ = 0.6·M_m on Task 1 with two discs; at
1e-11 it is within 1e-8 (≈1.35x the steps). Re-measured with the C⁴ blend (Task 1, the two
discs of benchmarks/bench_kernel.py, 9 μ over ±M_m / 5 over ±0.6·M_m): worst |Δθ(t₁)| 3.5e-8 /
6.1e-8 at 2e-10, 4.6e-8 / 3.1e-8 at 1e-10, 2.7e-8 / 2.4e-8 at 5e-11, 9.8e-9 / 1.8e-9 at 1e-11
(steps per shot 172, 183, 195, 222 over ±M_m): only 1e-11 agrees to 1e-8. A smoother g does
not lift that limit: with a C⁹ blend and φ = z¹⁰ (z = 1 − d/s), or φ = z¹⁰ of the squared
distance z = ((R + s)² − |q − c|²)/((R + s)² − R²) (smooth through the centre too),
solve_ivp's DOP853 against itself at 1e-13 (μ = −M_m, −M_m/4, M_m/2 of the same two discs)
was worst 7e-8–1e-7 off at 2e-10 (this C⁴ g: 5e-8), and with this g the error grows
steadily also over the stretches where g = 0: the potential sends the arm on faster, more
sensitive motions, which need the tighter tolerance whatever g's smoothness. At 1e-11 a shot
takes ≈ 2.1x the velocity cost's steps at 2e-10, so however cheap a step, the obstacle cost
stays below ≈ 0.47 of the velocity cost's shots/s."""
WEIGHT_CONDITION = 1e8
"""Largest condition number of a weight matrix W (beyond it J_W⁺ loses the digits
the closure tolerance needs)."""


@dataclasses.dataclass(frozen=True)
class CostSpec:
    """The integrand p = ½θ̇ᵀMθ̇ + ρg(θ) (eq. 6): build with :meth:`create`."""

    kind: str
    """``"velocity"`` (M = I), ``"weighted"`` (M = W constant) or ``"kinetic"`` (M(θ) inertia)."""
    weight: FloatArray
    """W, shape (n, n): the identity unless ``kind == "weighted"``."""
    rho: float
    """ρ, the weight of the potential term (0: no potential)."""
    potential: str
    """``"none"``, ``"manipulability"`` or ``"obstacles"``."""
    obstacles: FloatArray
    """Discs (cₓ, c_y, R), shape (k, 3) (k = 0 unless the potential is ``obstacles``)."""
    obstacle_range: float
    """Range s of the obstacle potential (length units)."""

    @classmethod
    def create(
        cls,
        kind: str = "velocity",
        *,
        n: int,
        reach: float,
        weights: ArrayLike | None = None,
        weight_matrix: ArrayLike | None = None,
        rho: float = 0.0,
        potential: str = "none",
        obstacles: ArrayLike = (),
    ) -> CostSpec:
        """Validated description of the cost for an ``n``-link arm of the given reach.

        Raises :class:`RedundancyError` for an unknown kind or potential, a weight of
        the wrong size, a matrix that is not symmetric positive definite, an obstacle
        that is not (x, y, R > 0), or a potential without what it needs.
        """
        require(kind in COST_KINDS, f"cost must be one of {', '.join(COST_KINDS)}, got {kind!r}")
        require(potential in POTENTIALS, f"potential must be one of {', '.join(POTENTIALS)}, got {potential!r}")
        require(np.isfinite(rho), f"ρ must be a finite number, got {rho}")
        W = np.eye(n)
        if kind == "weighted":
            require(
                (weights is None) != (weight_matrix is None),
                "the weighted cost needs either weights (a diagonal W) or a weight matrix, not both",
            )
            W = weight_from(n, weights=weights, weight_matrix=weight_matrix)
        else:
            require(
                weights is None and weight_matrix is None,
                f"weights are for the weighted cost, not the {kind} cost",
            )
        obs = np.asarray(obstacles, dtype=float).reshape(-1, 3) if np.size(obstacles) else np.zeros((0, 3))
        require(bool(np.all(np.isfinite(obs))), f"obstacles must be finite numbers, got {obs.tolist()}")
        for x, y, radius in obs:
            require(radius > 0, f"an obstacle's radius must be positive, got ({x:g}, {y:g}, {radius:g})")
        if potential == "obstacles":
            require(obs.shape[0] >= 1, "the obstacle potential needs at least one obstacle (x, y, radius)")
        else:
            require(obs.shape[0] == 0, f"obstacles need the obstacle potential, not {potential!r}")
        require(rho == 0.0 or potential != "none", f"ρ = {rho:g} needs a potential (manipulability or obstacles)")
        W.setflags(write=False)
        obs.setflags(write=False)
        return cls(
            kind=kind,
            weight=W,
            rho=float(rho),
            potential=potential,
            obstacles=obs,
            obstacle_range=OBSTACLE_RANGE * float(reach),
        )

    @property
    def has_potential(self) -> bool:
        """Whether ρ g contributes (ρ ≠ 0 and a potential chosen)."""
        return self.rho != 0.0 and self.potential != "none"

    def tolerance(self, default: float) -> float:
        """rtol = atol for the integrator: :data:`POTENTIAL_TOLERANCE` with the obstacle potential, else ``default``."""
        return min(default, POTENTIAL_TOLERANCE) if self.has_potential and self.potential == "obstacles" else default

    def kernel_parameters(self) -> tuple[int, FloatArray, float, int, FloatArray, float]:
        """(metric code, [W, W⁻¹] (2, n, n), ρ, potential code, discs (k, 3), s) for core._kernel."""
        W = np.ascontiguousarray(self.weight)
        mats = np.ascontiguousarray(np.stack([W, np.linalg.inv(W)]))
        code = POTENTIAL_CODES[self.potential] if self.has_potential else 0
        # a writable copy (also with discs), so the kernel sees one argument type
        obs = np.array(self.obstacles, dtype=float, order="C") if self.obstacles.size else np.zeros((0, 3))
        return (KIND_CODES[self.kind], mats, self.rho, code, obs, self.obstacle_range)

    def describe(self) -> str:
        """Short text: the kind, plus the potential term if any."""
        text = self.kind
        if self.kind == "weighted":
            W = self.weight
            if np.allclose(W, np.diag(np.diag(W)), rtol=0, atol=0):
                text += "(" + ",".join(f"{v:g}" for v in np.diag(W)) + ")"
            else:
                text += "(full W)"
        if self.has_potential:
            text += f" + {self.rho:g}·{self.potential}"
        return text


def weight_from(n: int, *, weights: ArrayLike | None = None, weight_matrix: ArrayLike | None = None) -> FloatArray:
    """W from per-joint weights (diagonal) or n·n numbers (row-major), checked SPD.

    Raises :class:`RedundancyError` saying why a matrix is refused: wrong count, not
    symmetric, not positive definite, or condition number above :data:`WEIGHT_CONDITION`.
    """
    if weights is not None:
        w = np.asarray(weights, dtype=float).reshape(-1)
        require(w.size == n, f"{n} links need {n} weights, got {w.size}")
        require(bool(np.all(np.isfinite(w)) and np.all(w > 0)), f"weights must be positive numbers, got {w.tolist()}")
        W = np.diag(w)
    else:
        m = np.asarray(weight_matrix, dtype=float).reshape(-1)
        require(m.size == n * n, f"a weight matrix for {n} links needs {n * n} numbers (row-major), got {m.size}")
        require(bool(np.all(np.isfinite(m))), "the weight matrix must be finite numbers")
        W = m.reshape(n, n)
        scale = float(np.max(np.abs(W)))
        asym = float(np.max(np.abs(W - W.T)))
        require(asym <= 1e-12 * scale, f"the weight matrix is not symmetric (|W − Wᵀ| up to {asym:.3g})")
        W = 0.5 * (W + W.T)
    eig = np.linalg.eigvalsh(W)
    require(eig[0] > 0, f"the weight matrix is not positive definite (smallest eigenvalue {eig[0]:.3g})")
    cond = float(eig[-1] / eig[0])
    require(cond <= WEIGHT_CONDITION, f"the weight matrix is too ill-conditioned (condition {cond:.3g} > {WEIGHT_CONDITION:g})")
    return np.ascontiguousarray(W)


def velocity_spec(n: int, reach: float) -> CostSpec:
    """The plain velocity cost (M = I, ρ = 0)."""
    return CostSpec.create("velocity", n=n, reach=reach)
