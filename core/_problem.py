"""A cyclic redundancy-resolution problem: arm, task, cost and start configuration."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._arm import Arm, as_angles, as_finite_vector, rounded
from ._cost import CostSpec
from ._errors import distinct, require
from ._task import CircleTask, Task
from ._tolerance import INTEGRATOR_TOL, TIGHTEST_TOL

FloatArray = NDArray[np.float64]
Cost = Literal["velocity", "kinetic", "weighted"]
COSTS: tuple[str, ...] = get_args(Cost)

START_TOLERANCE = 1e-6
"""Largest allowed miss of the start point by f(θ(t₀))."""
SINGULAR_START = 1e-3
"""Smallest allowed σ_min(J(θ₀)) relative to the arm's total length."""


def start_configuration(arm: Arm, task: Task, theta1: float | ArrayLike, *, elbow: str = "up") -> FloatArray:
    """θ(t₀) from θ₁ (θ₁..θₙ₋₂ for n > 3) and the elbow branch, tip on the start point.

    The paper's starts are ``theta1=π/4`` (solutions A, B) and ``theta1=-0.15π``
    (C, D), both with ``elbow="up"`` (θₙ < 0).
    """
    return arm.two_link_ik(theta1, task.start_point, elbow=elbow)


def _singular_start(sv_min: float, limit: float) -> str:
    return "θ(t₀) is at or near a singular configuration: σ_min(J) = {} (needs > {})".format(*distinct(sv_min, limit))


@dataclasses.dataclass(frozen=True)
class Problem:
    """Everything fixed before the search for μ: build with :meth:`create`."""

    arm: Arm
    """The planar arm."""
    task: Task
    """The cyclic task: eq. (24)'s circle (:class:`CircleTask`) or any closed path (:class:`Task`)."""
    theta0: FloatArray
    """Start configuration θ(t₀), shape (n,), with f(θ₀) = x(t₀)."""
    cost: Cost
    """The metric: ``"velocity"`` (M = I, eq. 11), ``"kinetic"`` (M(θ), eq. 10) or ``"weighted"`` (M = W)."""
    Z: FloatArray
    """Orthonormal null-space basis of J(θ₀), shape (n, n−2) (see :meth:`Arm.null_basis`)."""
    theta_dot_particular: FloatArray
    """J⁺ẋ(t₀), shape (n,): the particular part of θ̇(t₀) in eq. (17)."""
    manipulability: float
    """M_m = product of the singular values of J(θ₀); the sweep covers [−M_m, M_m]."""
    cost_spec: CostSpec
    """The whole integrand p = ½θ̇ᵀMθ̇ + ρg(θ) (eq. 6): metric, weight W, ρ, potential, obstacles."""
    integrator_tol: float = INTEGRATOR_TOL
    """rtol = atol of the compiled DOP853 for every shot of this problem (see :mod:`core._tolerance`)."""

    @classmethod
    def create(
        cls,
        arm: Arm,
        task: Task,
        theta0: ArrayLike,
        *,
        cost: str | CostSpec = "velocity",
        weights: ArrayLike | None = None,
        weight_matrix: ArrayLike | None = None,
        rho: float = 0.0,
        potential: str = "none",
        obstacles: ArrayLike = (),
        start_tolerance: float = START_TOLERANCE,
    ) -> Problem:
        """Validate the start and precompute Z, J⁺ẋ(t₀) and M_m.

        ``cost`` names the metric (``weights``/``weight_matrix``, ``rho``, ``potential``
        and ``obstacles`` complete it, see :class:`CostSpec`) or is a ready
        :class:`CostSpec` (then the other cost arguments must be left at their defaults).

        Raises :class:`RedundancyError` if the task leaves the workspace, θ₀ misses
        the start point by more than ``start_tolerance`` or J(θ₀) is (nearly) singular.
        (Only ``redundancy-lab reproduce`` loosens the tolerance, to run the paper's
        rounded θ(t₀) as printed.)
        """
        if isinstance(cost, CostSpec):
            require(
                weights is None and weight_matrix is None and rho == 0.0 and potential == "none" and np.size(obstacles) == 0,
                "give the cost either as a CostSpec or by its parts, not both",
            )
            require(cost.weight.shape == (arm.n, arm.n), f"the cost's weight is {cost.weight.shape}, the arm has {arm.n} links")
            spec = cost
        else:
            require(cost in COSTS, f"cost must be one of {', '.join(COSTS)}, got {cost!r}")
            spec = CostSpec.create(
                cost,
                n=arm.n,
                reach=float(arm.lengths.sum()),
                weights=weights,
                weight_matrix=weight_matrix,
                rho=rho,
                potential=potential,
                obstacles=obstacles,
            )
        theta0_arr = as_angles(theta0, "θ(t₀)")
        require(theta0_arr.size == arm.n, f"θ(t₀) needs {arm.n} angles for a {arm.n}-link arm, got {theta0_arr.size}")
        task.check_workspace(arm)
        miss = float(np.linalg.norm(arm.tip(theta0_arr) - task.start_point))
        require(
            miss <= start_tolerance,
            f"θ(t₀) = {rounded(theta0_arr)} puts the tip {miss:.3g} away from the start point "
            f"({task.start_point[0] + 0.0:g}, {task.start_point[1] + 0.0:g}); allowed is {start_tolerance:g}",
        )
        sv_min = arm.smallest_singular_value(theta0_arr)
        limit = SINGULAR_START * float(arm.lengths.sum())
        require(
            sv_min > limit,
            _singular_start(sv_min, limit),
        )
        J = arm.jacobian(theta0_arr)
        pinv = J.T @ np.linalg.inv(J @ J.T)
        theta0_arr.setflags(write=False)
        return cls(
            arm=arm,
            task=task,
            theta0=theta0_arr,
            cost=spec.kind,  # type: ignore[arg-type]
            cost_spec=spec,
            Z=arm.null_basis(theta0_arr),
            theta_dot_particular=pinv @ task.velocity(task.t0),
            manipulability=arm.manipulability(theta0_arr),
            integrator_tol=spec.tolerance(INTEGRATOR_TOL),  # tighter with obstacle discs
        )

    @property
    def n_mu(self) -> int:
        """Dimension of μ: the degree of redundancy n − 2."""
        return self.arm.n - 2

    @property
    def kinetic(self) -> bool:
        """Whether the cost is the kinetic energy."""
        return self.cost == "kinetic"

    def metric(self, theta: ArrayLike) -> FloatArray:
        """M(θ) of the cost's ½θ̇ᵀMθ̇ (I, W or the inertia), shape (n, n)."""
        if self.cost == "kinetic":
            return self.arm.inertia(theta)
        return np.array(self.cost_spec.weight)

    def theta_dot0(self, mu: ArrayLike) -> FloatArray:
        """θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17)."""
        return self.theta_dot_particular - self.Z @ self.mu_vector(mu)

    def mu_of(self, theta_dot0: ArrayLike) -> FloatArray:
        """The μ of eq. (17) whose θ̇(t₀) is ``theta_dot0`` (its null-space part in the basis Z), shape (n−2,)."""
        return -self.Z.T @ (np.asarray(theta_dot0, dtype=float) - self.theta_dot_particular)

    def mu_vector(self, mu: ArrayLike) -> FloatArray:
        """μ as a validated vector of length n − 2 (a scalar is accepted for n = 3)."""
        return as_finite_vector(mu, "μ", length=self.n_mu)

    def with_start(self, theta0: ArrayLike) -> Problem:
        """The same arm, task, cost and integrator tolerance from another start configuration.

        The checks of :meth:`create` except the workspace (same arm and task), from one
        kernel call: the tip miss, σ_min(J) = √λ_min(JJᵀ) and M_m = √det(JJᵀ) in closed
        form (the continuation and the periodic solve build thousands of these).
        """
        th = as_finite_vector(theta0, "θ(t₀)")
        arm, task = self.arm, self.task
        require(th.size == arm.n, f"θ(t₀) needs {arm.n} angles for a {arm.n}-link arm, got {th.size}")
        points, J = arm.terms(th)[:2]
        start = task.start_point
        miss = float(math.hypot(points[-1, 0] - start[0], points[-1, 1] - start[1]))
        require(
            miss <= START_TOLERANCE,
            f"θ(t₀) = {np.round(th, 6).tolist()} puts the tip {miss:.3g} away from the start point "
            f"({start[0] + 0.0:g}, {start[1] + 0.0:g}); allowed is {START_TOLERANCE:g}",
        )
        G = J @ J.T
        det = float(G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0])
        half = 0.5 * float(G[0, 0] + G[1, 1])
        sv_min = math.sqrt(max(half - math.sqrt(max(half * half - det, 0.0)), 0.0))
        limit = SINGULAR_START * float(arm.lengths.sum())
        require(sv_min > limit, _singular_start(sv_min, limit))
        if arm.n == 3:
            z = np.cross(J[1], J[0])
            Z = (z / float(np.linalg.norm(z)))[:, None]
        else:
            Z = arm.null_basis(th)
        G_inv = np.array([[G[1, 1], -G[0, 1]], [-G[1, 0], G[0, 0]]]) / det
        th.setflags(write=False)
        return dataclasses.replace(
            self,
            theta0=th,
            Z=Z,
            theta_dot_particular=J.T @ (G_inv @ task.velocity(task.t0)),
            manipulability=math.sqrt(max(det, 0.0)),
        )

    def with_integrator_tol(self, tol: float) -> Problem:
        """The same problem integrated at rtol = atol = ``tol`` (clipped to [TIGHTEST_TOL, 1e-6])."""
        require(math.isfinite(tol) and tol > 0, f"the integrator tolerance must be positive, got {tol}")
        return dataclasses.replace(self, integrator_tol=float(min(max(tol, TIGHTEST_TOL), 1e-6)))

    def describe(self) -> str:
        """One line naming the inputs, for titles and tables."""
        lengths = ",".join(f"{v:g}" for v in self.arm.lengths)
        th = ", ".join(f"{v:.4f}" for v in self.theta0)
        task = self.task
        where = f"R={task.radius:g}, C={task.center:g}" if isinstance(task, CircleTask) else f"task={task.describe()}"
        return f"l=({lengths}), {where}, cost={self.cost_spec.describe()}, θ(t₀)=({th})"
