"""An independent check of the periodic optimum: Fourier pseudospectral collocation with CasADi + IPOPT.

Test helper only (never imported by the product). It solves, with no shooting, no fiber and no
Euler–Lagrange equations, the problem that ``optimize_start`` answers by continuation:

    minimise r = ∫₀¹ p(θ, θ̇) dt  subject to  f(θ(t)) = x(t) for all t,  θ(1) = θ(0),  θ̇(1) = θ̇(0),

with θ(0) free, p = ½‖θ̇‖² (velocity) or ½θ̇ᵀM(θ)θ̇ (kinetic energy of point masses mᵢ at the
links' distal ends), x(t) = (−R cos 2πt + C, −R sin 2πt) (eq. 24).

Discretisation: periodic (Fourier) pseudospectral collocation. The unknowns are θ_j = θ(t_j) at
N equispaced nodes t_j = j/N, j = 0..N−1; θ(t) is their trigonometric interpolant, so θ̇(t_j) = (θD)_j
with the Fourier differentiation matrix D, and r = (1/N)Σ_j p(θ_j, θ̇_j) (the trapezoidal rule,
which is the exact integral of the interpolant's band-limited part). The constraints are the tip
on the circle at every node, f(θ_j) = x(t_j). (θ̇_j are unknowns too, tied by the linear
constraint θ̇ = θD, which keeps the Hessian of the Lagrangian block-diagonal and the NLP cheap
to build; it is the same discretisation.) The interpolant is 1-periodic with all its
derivatives, so θ(1) = θ(0) and θ̇(1) = θ̇(0) hold by construction and need no constraint rows;
θ(0) = θ_0 is an ordinary unknown. Why Fourier rather than Legendre–Gauss–Radau or
Hermite–Simpson: the optimal motion is periodic and analytic, so the trigonometric interpolant
converges exponentially in N (the error is checked by refinement in tests/test_collocation.py:
it falls below 1e-12 in r at N = 96 on Task 1), and there are no end nodes at which the
periodicity of θ̇ would have to be imposed separately.

The kinematics are written out here (tip f(θ) = Σ lₖ e^{iφₖ}, φₖ = θ₁ + … + θₖ; point-mass
velocities vᵢ = Σ_{k≤i} lₖ φ̇ₖ (−sin φₖ, cos φₖ), so ½θ̇ᵀMθ̇ = ½Σ mᵢ‖vᵢ‖²), not taken from
``redundancy_lab.core``. IPOPT gets CasADi's exact first and second derivatives.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time

import casadi as ca
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

IPOPT_TOL = 1e-10
"""IPOPT's tolerance on the KKT error of min r/r_seed (only "Solve_Succeeded" counts as success)."""


def fourier_differentiation(nodes: int) -> FloatArray:
    """D with (θD)_j = θ̇(t_j) of the trigonometric interpolant of period 1, shape (N, N) (Nyquist mode dropped for even N)."""
    k = np.fft.fftfreq(nodes, d=1.0 / nodes)
    if nodes % 2 == 0:
        k[nodes // 2] = 0.0
    F = np.fft.fft(np.eye(nodes), axis=0)
    D_col = np.real(np.fft.ifft(2j * math.pi * k[:, None] * F, axis=0))  # θ̇ = D_col @ θ (column vectors)
    return D_col.T


@dataclasses.dataclass(frozen=True)
class CollocationResult:
    """One IPOPT solve of the periodic collocation."""

    t: FloatArray
    """Nodes t_j = j/N, shape (N,)."""
    theta: FloatArray
    """θ(t_j), shape (N, n)."""
    theta_dot: FloatArray
    """θ̇(t_j) of the interpolant, shape (N, n)."""
    r: float
    """r = (1/N)Σ p at the solution."""
    success: bool
    """Whether IPOPT reported success."""
    status: str
    """IPOPT's return status."""
    iterations: int
    """IPOPT iterations."""
    constraint_violation: float
    """max_j ‖f(θ_j) − x(t_j)‖."""
    derivative_mismatch: float
    """max |θ̇_j − (θD)_j|: how well the solve kept the velocity unknowns the interpolant's derivative."""
    solve_s: float
    """Wall time of the solve alone (the NLP is built beforehand)."""

    @property
    def theta0(self) -> FloatArray:
        """θ(t₀) = θ(0), shape (n,)."""
        return self.theta[0]


class PeriodicCollocation:
    """The NLP for one arm, task, cost and N, built once; :meth:`solve` runs IPOPT from a seed."""

    def __init__(
        self,
        lengths: FloatArray,
        masses: FloatArray,
        radius: float,
        center: float,
        *,
        cost: str,
        nodes: int,
        tol: float = IPOPT_TOL,
        rho: float = 0.0,
        obstacles: FloatArray | None = None,
        obstacle_range: float = 1.0,
        start: FloatArray | None = None,
    ) -> None:
        """``rho``, ``obstacles`` (k, 3) and ``obstacle_range`` add ρ·g of the obstacle
        potential (:func:`obstacle_potential`); ``start`` fixes θ(0) (else it is free)."""
        assert cost in ("velocity", "kinetic")
        self.n = n = len(lengths)
        self.nodes = N = int(nodes)
        self.t = np.arange(N) / N
        self.D = fourier_differentiation(N)
        # one node, in SX: tip position and the integrand p(θ_j, θ̇_j)
        q = ca.SX.sym("q", n)
        v = ca.SX.sym("v", n)
        phi, phi_dot = [q[0]], [v[0]]
        for k in range(1, n):
            phi.append(phi[-1] + q[k])
            phi_dot.append(phi_dot[-1] + v[k])
        tip = ca.vertcat(
            sum(float(lengths[k]) * ca.cos(phi[k]) for k in range(n)),
            sum(float(lengths[k]) * ca.sin(phi[k]) for k in range(n)),
        )
        if cost == "velocity":
            power = 0.5 * ca.sumsqr(v)
        else:
            vx = vy = power = 0
            for i in range(n):  # point mass m_i at the distal end of link i
                vx = vx - float(lengths[i]) * phi_dot[i] * ca.sin(phi[i])
                vy = vy + float(lengths[i]) * phi_dot[i] * ca.cos(phi[i])
                power = power + 0.5 * float(masses[i]) * (vx**2 + vy**2)
        if rho != 0.0:
            joints = [(0.0, 0.0)]
            for k in range(n):
                joints.append(
                    (joints[-1][0] + float(lengths[k]) * ca.cos(phi[k]), joints[-1][1] + float(lengths[k]) * ca.sin(phi[k]))
                )
            power = power + float(rho) * obstacle_potential(joints, np.asarray(obstacles, dtype=float), obstacle_range)
        node = ca.Function("node", [q, v], [tip, power]).map(N)
        # the unknowns: θ_j and θ̇_j at every node, tied by θ̇ = θD (linear), so the Hessian stays block-diagonal
        theta = ca.MX.sym("theta", n, N)
        theta_dot = ca.MX.sym("theta_dot", n, N)
        tips, powers = node(theta, theta_dot)
        a = 2.0 * math.pi * self.t
        target = ca.DM(np.vstack([-radius * np.cos(a) + center, -radius * np.sin(a)]))
        g = ca.vertcat(ca.vec(tips - target), ca.vec(theta_dot - ca.mtimes(theta, ca.DM(self.D))))
        if start is not None:  # θ(0) fixed: the problem a fixed-start shooting answers
            g = ca.vertcat(g, theta[:, 0] - ca.DM(np.asarray(start, dtype=float)))
        r = ca.sum2(powers) / N
        scale = ca.MX.sym("scale")  # IPOPT minimises r/scale, scale = the seed's r, so its tolerance is relative
        self._g = ca.Function("g", [theta, theta_dot], [tips - target])
        self._r = ca.Function("r", [theta, theta_dot], [r])
        nlp = {"x": ca.vertcat(ca.vec(theta), ca.vec(theta_dot)), "p": scale, "f": r / scale, "g": g}
        options = {
            "ipopt.tol": tol,
            "ipopt.constr_viol_tol": 1e-11,  # θ̇ − θD carries round-off ~1e-14·‖D‖·‖θ‖, ‖D‖ ≈ πN
            "ipopt.max_iter": 500,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "print_time": False,
        }
        self.solver = ca.nlpsol("periodic_collocation", "ipopt", nlp, options)

    def solve(self, seed: FloatArray) -> CollocationResult:
        """Run IPOPT from θ at the nodes ``seed`` (shape (N, n)) with the tip constraints as equalities."""
        seed = np.asarray(seed, dtype=float)
        assert seed.shape == (self.nodes, self.n), seed.shape
        seed_dot = self.D.T @ seed  # θ̇ of the seed's interpolant, (N, n)
        x0 = np.concatenate([seed.reshape(-1), seed_dot.reshape(-1)])  # ca.vec stacks the (n, N) columns = rows of (N, n)
        tic = time.perf_counter()
        scale = float(self._r(seed.T, seed_dot.T))
        sol = self.solver(x0=x0, p=scale, lbg=0.0, ubg=0.0)
        elapsed = time.perf_counter() - tic
        stats = self.solver.stats()
        x = np.array(sol["x"]).ravel()
        m = self.n * self.nodes
        theta = x[:m].reshape(self.nodes, self.n)
        theta_dot = x[m:].reshape(self.nodes, self.n)
        viol = np.array(self._g(theta.T, theta_dot.T))
        return CollocationResult(
            t=self.t.copy(),
            theta=theta,
            theta_dot=theta_dot,
            r=float(self._r(theta.T, theta_dot.T)),
            success=str(stats["return_status"]) == "Solve_Succeeded",
            status=str(stats["return_status"]),
            iterations=int(stats["iter_count"]),
            constraint_violation=float(np.max(np.hypot(viol[0], viol[1]))),
            derivative_mismatch=float(np.abs(theta_dot - self.D.T @ theta).max()),
            solve_s=elapsed,
        )


SEGMENT_BLEND = 0.05
"""δ of the smoothed clamp (the README's definition of the obstacle potential)."""


def _smoothed_clamp(u):
    """σ(u): clamp(u, 0, 1) smoothed over |u| < δ and |u − 1| < δ by 2δ(7x⁵ − 14x⁶ + 10x⁷ − 2.5x⁸)."""
    d = SEGMENT_BLEND

    def blend(x):
        return 2.0 * d * x**5 * (7.0 - 14.0 * x + 10.0 * x**2 - 2.5 * x**3)

    return ca.if_else(
        u <= -d,
        0.0,
        ca.if_else(
            u < d,
            blend((u + d) / (2 * d)),
            ca.if_else(u <= 1 - d, u, ca.if_else(u < 1 + d, 1.0 - blend((1 - u + d) / (2 * d)), 1.0)),
        ),
    )


def obstacle_potential(joints, discs: FloatArray, reach_s: float):
    """g = Σ_discs Σ_links (1 − d/s)⁵₊, d = |q − c| − R, q = a + σ(u)(b − a) the smoothed nearest point of link ab."""
    g = 0
    for (ax, ay), (bx, by) in itertools.pairwise(joints):
        rx, ry = bx - ax, by - ay
        for cx, cy, radius in discs:
            u = ((cx - ax) * rx + (cy - ay) * ry) / (rx**2 + ry**2)
            sig = _smoothed_clamp(u)
            dist = ca.sqrt((ax + sig * rx - cx) ** 2 + (ay + sig * ry - cy) ** 2)
            g = g + ca.fmax(1.0 - (dist - radius) / reach_s, 0.0) ** 5
    return g


def collocation_for(problem, nodes: int, **kwargs) -> PeriodicCollocation:
    """The NLP for a :class:`redundancy_lab.core.Problem`'s arm, task and cost."""
    return PeriodicCollocation(
        np.asarray(problem.arm.lengths),
        np.asarray(problem.arm.masses),
        problem.task.radius,
        problem.task.center,
        cost=problem.cost,
        nodes=nodes,
        **kwargs,
    )


def seed_from(problem, mu, nodes: int) -> FloatArray:
    """θ(t_j) at the N nodes of the periodic solution of ``problem`` with μ_f = ``mu`` (core's ``trajectory``), shape (N, n)."""
    from redundancy_lab.core import trajectory

    _, theta, _, _ = trajectory(problem, mu, samples=nodes + 1)
    assert np.all(np.isfinite(theta)), "the seed trajectory failed"
    return theta[:nodes]


LADDER = (64, 96, 128, 192, 256, 384, 512)
"""Node counts tried in turn by :func:`refined` (Task 1's kinetic class 3, r* = 661.9, a fast motion, needs 384:
its r at 256 nodes is still 8e-8 off; at 384 and 512 they agree to 3e-12)."""

_NLPS: dict[tuple, PeriodicCollocation] = {}


def cached_collocation(problem, nodes: int) -> PeriodicCollocation:
    """:func:`collocation_for`, built once per arm, task, cost and N in this process."""
    key = (tuple(problem.arm.lengths), tuple(problem.arm.masses), problem.task.radius, problem.task.center, problem.cost, nodes)
    if key not in _NLPS:
        _NLPS[key] = collocation_for(problem, nodes)
    return _NLPS[key]


class Unresolved(Exception):
    """The discretisation error stayed above the asked accuracy up to the largest N of the ladder."""


@dataclasses.dataclass(frozen=True)
class Refined:
    """A collocation solve at the first N of :data:`LADDER` that agrees with the previous N to the asked accuracy."""

    result: CollocationResult
    """The solve at ``nodes``."""
    nodes: int
    """N used."""
    r_change: float
    """|r_N − r_N′| against the previous N′ of the ladder (the discretisation error estimate)."""
    theta0_change: float
    """max |θ₀,N − θ₀,N′|."""
    history: tuple[tuple[int, float, str], ...]
    """(N, r, IPOPT status) of every solve."""


def refined(problem, seed_at, *, r_tol: float, theta_tol: float, ladder: tuple[int, ...] = LADDER) -> Refined:
    """Solve at increasing N (seeded by ``seed_at(N)``, shape (N, n)) until r and θ₀ change by less than the tolerances.

    Raises AssertionError if IPOPT fails; :class:`Unresolved` if the ladder ends first.
    """
    previous: CollocationResult | None = None
    history: list[tuple[int, float, str]] = []
    for nodes in ladder:
        result = cached_collocation(problem, nodes).solve(seed_at(nodes))
        history.append((nodes, result.r, result.status))
        assert result.success, f"IPOPT failed at N = {nodes}: {result.status}"
        if previous is not None:
            dr = abs(result.r - previous.r)
            dtheta = float(np.abs(result.theta0 - previous.theta0).max())
            if dr < r_tol and dtheta < theta_tol:
                return Refined(result, nodes, dr, dtheta, tuple(history))
        previous = result
    raise Unresolved(f"the collocation did not converge in N over {ladder}: {history}")
