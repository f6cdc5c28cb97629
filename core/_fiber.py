"""Self-motion manifolds (fibers) of the 3-link arm and the fiber coordinate s.

The fiber f⁻¹(x) of a tip position x is the set of joint vectors θ with f(θ) = x:
for three links and a two-dimensional task it is a closed curve in joint space (the
"set of the inverse kinematic solutions" the paper draws in Fig. 4).

Geometry. Put d = |x|, φ = arg x and θ₁ = φ + u. Joint 2 sits at l₁e^{iθ₁}, at the
distance ρ(u) with ρ² = l₁² + d² − 2l₁d·cos u from x. Links 2–3 reach x iff
|l₂ − l₃| ≤ ρ ≤ l₂ + l₃. In the *simple* case handled here

  (a) |d − l₁| < l₂ + l₃        (x reachable, not on the workspace boundary),
  (b) d + l₁ > l₂ + l₃          (θ₁ cannot turn all the way round),
  (c) |d − l₁| > |l₂ − l₃|      (the folded bound ρ = |l₂ − l₃| never becomes active),

the reachable θ₁ form one interval [φ − α, φ + α], cos α = (l₁² + d² − (l₂ + l₃)²)/(2l₁d),
whose ends are the configurations with links 2–3 stretched (θ₃ = 0). Over its
interior there are two inverse-kinematic branches, elbow up (θ₃ < 0, the paper's)
and elbow down (θ₃ > 0), which join at the two ends into one smooth closed curve.

Fiber coordinate. s ∈ (−π, π] with

    θ₁ = φ + α·cos s,  elbow up for s ∈ (−π, 0), elbow down for s ∈ (0, π);

s = 0 is the joining point θ₁ = φ + α and s = π the one at θ₁ = φ − α. This is a
smooth (analytic) regular parameterisation of the whole curve, also through the
joining points: there θ₃ ∝ s (resp. π − s) to first order, because

    sin²(θ₃/2) = (l₁d / l₂l₃)·sin(α cos²(s/2))·sin(α sin²(s/2)),

which follows from (l₂ + l₃)² − ρ² = 4l₂l₃ sin²(θ₃/2) = 4l₁d sin((α+u)/2) sin((α−u)/2).
The same identity gives s back from θ without the ill-conditioned acos near the ends.

Hole. The tip distance d(θ₂, θ₃) = |l₁ + l₂e^{iθ₂} + l₃e^{i(θ₂+θ₃)}| does not depend on
θ₁, so the fiber projects one-to-one onto the level set {d(θ₂, θ₃) = |x|} of the
θ₃–θ₂ plane. d has its maximum l₁ + l₂ + l₃ at the stretched configuration
(θ₂, θ₃) = (0, 0) and its other critical values |l₁ ± l₂ ± l₃| at θ₂, θ₃ ∈ {0, π}.
For |x| strictly between the largest of those other values and l₁ + l₂ + l₃ the
level set is a single simple closed curve inside (−π, π)² around (0, 0), the
stretched configuration that the fiber (and any loop on the family of fibers of a
task) cannot reach. :attr:`FiberCurve.hole` names that point; as s increases the
θ₃–θ₂ projection runs once counter-clockwise around it (θ₃ horizontal, θ₂ vertical).

Angles are taken modulo 2π where a representative has to be chosen: θ₁ ∈ φ + [−α, α]
with φ ∈ (−π, π], θ₃ ∈ (−π, π) and θ₂ on the continuous branch that lies in (−π, π]
at s = 0.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._arm import Arm, as_finite_vector
from ._cache import njit
from ._common import TWO_PI, wrap_angle
from ._errors import RedundancyError, require
from ._task import Task

FloatArray = NDArray[np.float64]

ON_FIBER_TOLERANCE = 1e-6
"""Largest joint-space distance (rad, modulo 2π) of a θ accepted as lying on a fiber."""
MARGIN = 1e-9
"""Relative margin (times l₁ + l₂ + l₃) kept from the distances where the fiber changes shape."""


@dataclasses.dataclass(frozen=True)
class FiberCurve:
    """The self-motion manifold f⁻¹(x) of a 3-link arm as a closed polyline."""

    s: FloatArray
    """Fiber coordinate, shape (K,), equally spaced over [−π, π] (the last row repeats the first point)."""
    theta: FloatArray
    """Joint vectors θ(s) on the fiber, shape (K, 3); f(θ) = x for every row."""
    x: FloatArray
    """The tip position x whose fiber this is, shape (2,)."""
    theta1_range: tuple[float, float]
    """Reachable interval [θ₁⁻, θ₁⁺] = φ ∓ α; its ends (s = π, s = 0) are the joining points."""
    hole: tuple[float, float] | None
    """(θ₂, θ₃) of the stretched configuration the θ₃–θ₂ projection encircles once, or None if it does not."""
    orientation: int
    """Winding of the θ₃–θ₂ projection around ``hole`` as s increases (+1 counter-clockwise; 0 without a hole)."""

    @property
    def closed(self) -> bool:
        """Whether the polyline closes (first and last rows coincide); always true for a returned curve."""
        return bool(np.allclose(self.theta[0], self.theta[-1], atol=1e-12))

    @property
    def elbow_up(self) -> FloatArray:
        """Rows of the elbow-up branch (θ₃ < 0, s ∈ (−π, 0)), shape (·, 3)."""
        return self.theta[(self.s > -math.pi) & (self.s < 0.0)]

    @property
    def elbow_down(self) -> FloatArray:
        """Rows of the elbow-down branch (θ₃ > 0, s ∈ (0, π)), shape (·, 3)."""
        return self.theta[(self.s > 0.0) & (self.s < math.pi)]


@dataclasses.dataclass(frozen=True)
class _Geometry:
    """Constants of one simple fiber (module docstring)."""

    x: FloatArray
    """Tip position."""
    d: float
    """|x|."""
    phi: float
    """arg x ∈ (−π, π]."""
    alpha: float
    """Half-width of the θ₁ interval."""
    lengths: tuple[float, float, float]
    """l₁, l₂, l₃."""
    theta2_shift: float
    """Multiple of 2π that puts θ₂(s = 0) into (−π, π]."""

    @property
    def shape(self) -> tuple[float, float, float, float, float, float]:
        """(φ, α, d, l₁, l₂, l₃), as :func:`_coordinates_kernel` takes them."""
        return (self.phi, self.alpha, self.d, *self.lengths)


def critical_distances(arm: Arm) -> FloatArray:
    """The critical values |l₁ ± l₂ ± l₃| of the tip distance d(θ₂, θ₃), descending (3 links only)."""
    _require_three(arm)
    l1, l2, l3 = (float(v) for v in arm.lengths)
    return np.array(sorted({abs(l1 + a * l2 + b * l3) for a in (1, -1) for b in (1, -1)}, reverse=True))


def hole_band(arm: Arm) -> tuple[float, float]:
    """Open interval of |x| whose fibers encircle the stretched configuration (θ₂, θ₃) = (0, 0).

    It runs from the largest non-maximal critical value of d(θ₂, θ₃) to l₁ + l₂ + l₃.
    """
    values = critical_distances(arm)
    lower = float(values[1]) if values.size > 1 else 0.0
    return lower, float(values[0])


def _require_three(arm: Arm) -> None:
    require(arm.n == 3, f"self-motion fibers are implemented for 3 links only (one degree of redundancy), got {arm.n}")


_GEOMETRIES: dict[tuple[float, ...], _Geometry] = {}
"""Fibers already set up, by (l₁, l₂, l₃, x, y): the continuation and the periodic solve ask for one fiber
thousands of times (a few hundred entries at most in a session; cleared when it grows past 256)."""


def _geometry(arm: Arm, x: ArrayLike) -> _Geometry:
    _require_three(arm)
    xv = as_finite_vector(x, "tip position x", length=2)
    key = (*(float(v) for v in arm.lengths), float(xv[0]), float(xv[1]))
    known = _GEOMETRIES.get(key)
    if known is not None:
        return known
    if len(_GEOMETRIES) > 256:
        _GEOMETRIES.clear()
    xv = xv.copy()
    xv.setflags(write=False)  # shared by every caller from now on
    geo = _fresh_geometry(arm, xv)
    _GEOMETRIES[key] = geo
    return geo


def _fresh_geometry(arm: Arm, xv: FloatArray) -> _Geometry:
    l1, l2, l3 = (float(v) for v in arm.lengths)
    d = float(math.hypot(xv[0], xv[1]))
    margin = MARGIN * (l1 + l2 + l3)
    where = f"|x| = {d:.9g} (x = ({xv[0]:.6g}, {xv[1]:.6g}))"
    inner, outer = arm.reach
    require(
        abs(d - l1) < l2 + l3 - margin,
        f"{where} is on or beyond the workspace boundary (reach [{inner:g}, {outer:g}]): "
        "the fiber is a point or empty, not a closed curve",
    )
    require(
        d + l1 > l2 + l3 + margin,
        f"{where}: θ₁ can turn all the way round (|x| + l₁ ≤ l₂ + l₃ = {l2 + l3:g}); the fiber is not the simple "
        "closed curve over a θ₁ interval this module handles",
    )
    require(
        abs(d - l1) > abs(l2 - l3) + margin,
        f"{where}: the folded bound |l₂ − l₃| = {abs(l2 - l3):g} becomes active (||x| − l₁| ≤ |l₂ − l₃|); the fiber "
        "has more than the two joined elbow branches",
    )
    cos_alpha = (l1 * l1 + d * d - (l2 + l3) ** 2) / (2.0 * l1 * d)
    alpha = math.acos(min(1.0, max(-1.0, cos_alpha)))
    phi = math.atan2(xv[1], xv[0])
    geo = _Geometry(x=xv, d=d, phi=phi, alpha=alpha, lengths=(l1, l2, l3), theta2_shift=0.0)
    theta2_at_0 = float(_theta2(geo, np.array([alpha]), np.zeros(1))[0])
    shift = -TWO_PI * math.floor((theta2_at_0 + math.pi) / TWO_PI)
    if theta2_at_0 + shift <= -math.pi:
        shift += TWO_PI
    return dataclasses.replace(geo, theta2_shift=shift)


def _theta3(geo: _Geometry, s: FloatArray) -> FloatArray:
    """θ₃(s) from sin²(θ₃/2) = (l₁d/l₂l₃)·sin(α cos²(s/2))·sin(α sin²(s/2)), sign of s."""
    l1, l2, l3 = geo.lengths
    c2 = np.cos(0.5 * s) ** 2
    s2 = np.sin(0.5 * s) ** 2
    q = (l1 * geo.d / (l2 * l3)) * np.sin(geo.alpha * c2) * np.sin(geo.alpha * s2)
    return np.sign(np.sin(s)) * 2.0 * np.arcsin(np.sqrt(np.clip(q, 0.0, 1.0)))


def _theta2(geo: _Geometry, u: FloatArray, theta3: FloatArray) -> FloatArray:
    """θ₂ on the continuous branch: arg(x − l₁e^{iθ₁}) − θ₁ − arg(l₂ + l₃e^{iθ₃})."""
    l1, l2, l3 = geo.lengths
    if geo.d >= l1:  # arg(d − l₁e^{iu}) without a branch cut on |u| < π
        gamma = np.arctan2(-l1 * np.sin(u), geo.d - l1 * np.cos(u))
    else:
        gamma = math.pi + np.arctan2(l1 * np.sin(u), l1 * np.cos(u) - geo.d)
    beta = np.arctan2(l3 * np.sin(theta3), l2 + l3 * np.cos(theta3))
    return gamma - u - beta + geo.theta2_shift


def _points(geo: _Geometry, s: FloatArray) -> FloatArray:
    u = geo.alpha * np.cos(s)
    theta3 = _theta3(geo, s)
    return np.stack([geo.phi + u, _theta2(geo, u, theta3), theta3], axis=-1)


def _coordinates(geo: _Geometry, theta: FloatArray) -> FloatArray:
    """Fiber coordinate s of joint vectors assumed to lie on the fiber, shape (K,); NaN for a row with a NaN
    (:func:`_coordinates_kernel`)."""
    out = np.empty(len(theta))
    _coordinates_kernel(np.ascontiguousarray(theta, dtype=float), geo.shape, out)
    return out


@njit(cache=True, nogil=True)
def _coordinates_kernel(theta: FloatArray, shape: tuple[float, ...], out: FloatArray) -> None:
    """out[i] ← the fiber coordinate s ∈ (−π, π] of row i of θ (NaN for a row with a NaN), ``shape`` = (φ, α, d, l₁,
    l₂, l₃). Compiled, row by row: the lockstep scans ask for a few dozen rows a call, where numpy's per-call cost
    dominated.

    cos s = u/α in the middle of the θ₁ interval; near its ends the half-gap to the
    nearer end comes from θ₃ (module docstring), so s stays accurate to round-off
    at the joining points.
    """
    phi, alpha, d, l1, l2, l3 = shape
    for i in range(theta.shape[0]):
        if not (math.isfinite(theta[i, 0]) and math.isfinite(theta[i, 1]) and math.isfinite(theta[i, 2])):
            out[i] = math.nan
            continue
        u = (theta[i, 0] - phi + math.pi) % TWO_PI - math.pi
        theta3 = (theta[i, 2] + math.pi) % TWO_PI - math.pi
        # P = sin((α+u)/2)·sin((α−u)/2) from θ₃; the smaller half-gap g solves sin g·sin(α − g) = P,
        # i.e. tan g = 2P / (sin α + sqrt(1 − (cos α + 2P)²)) (the stable root of a quadratic).
        P = l2 * l3 * math.sin(0.5 * theta3) ** 2 / (l1 * d)
        disc = math.sqrt(max(1.0 - (math.cos(alpha) + 2.0 * P) ** 2, 0.0))
        gap = math.atan(2.0 * P / (math.sin(alpha) + disc))
        ratio = min(max(gap / alpha, 0.0), 1.0)
        if u > 0.5 * alpha:  # sin²(s/2) = (α − u)/(2α) = gap/α
            magnitude = 2.0 * math.asin(math.sqrt(ratio))
        elif u < -0.5 * alpha:  # cos²(s/2) = (α + u)/(2α) = gap/α
            magnitude = math.pi - 2.0 * math.asin(math.sqrt(ratio))
        else:
            magnitude = math.acos(min(max(u / alpha, -1.0), 1.0))
        s = -magnitude if theta3 < 0.0 else magnitude
        out[i] = math.pi if s <= -math.pi else s


def fiber_curve(arm: Arm, x: ArrayLike, *, samples: int = 721) -> FiberCurve:
    """The self-motion manifold f⁻¹(x) as a closed curve, both elbow branches joined.

    Args:
        arm: A 3-link arm.
        x: Tip position, shape (2,).
        samples: Number K ≥ 5 of points, equally spaced in the fiber coordinate over
            [−π, π]; the last repeats the first so the polyline is closed.

    Raises:
        RedundancyError: For n ≠ 3 or where the fiber is not one simple closed curve
            over a θ₁ interval (x on the workspace boundary, θ₁ free to turn round,
            or the folded bound |l₂ − l₃| active); the message says which.
    """
    require(int(samples) == samples and samples >= 5, f"a fiber curve needs at least 5 samples, got {samples}")
    geo = _geometry(arm, x)
    s = np.linspace(-math.pi, math.pi, int(samples))
    theta = _points(geo, s)
    theta[-1] = theta[0]  # s = ±π is one point
    lower, upper = hole_band(arm)
    margin = MARGIN * upper
    hole: tuple[float, float] | None = None
    orientation = 0
    if lower + margin < geo.d < upper - margin:
        hole = (0.0, 0.0)
        turns = np.sum(np.diff(np.unwrap(np.arctan2(theta[:, 1], theta[:, 2])))) / TWO_PI
        orientation = round(turns)
    return FiberCurve(
        s=s,
        theta=theta,
        x=geo.x,
        theta1_range=(geo.phi - geo.alpha, geo.phi + geo.alpha),
        hole=hole,
        orientation=orientation,
    )


def fiber_points(arm: Arm, x: ArrayLike, s: ArrayLike) -> FloatArray:
    """θ at fiber coordinates ``s`` (any shape (...)) of the fiber of x, shape (..., 3)."""
    geo = _geometry(arm, x)
    s_arr = np.asarray(s, dtype=float)
    require(bool(np.all(np.isfinite(s_arr))), "fiber coordinates must be finite")
    return _points(geo, s_arr)


def fiber_coordinates(arm: Arm, x: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Fiber coordinates s ∈ (−π, π] of joint vectors on the fiber of x, shape (K,), unchecked.

    Rows that are NaN give NaN. Use :func:`fiber_coordinate` to validate a single θ.
    """
    geo = _geometry(arm, x)
    th = np.atleast_2d(np.asarray(theta, dtype=float))
    require(th.shape[1] == 3, f"joint vectors need 3 angles, got shape {th.shape}")
    return _coordinates(geo, th)


def start_on_fiber(arm: Arm, task: Task, s: float) -> FloatArray:
    """θ(t₀) at fiber coordinate ``s`` of the fiber of the start point x(t₀).

    ``s`` is taken modulo 2π. s ∈ (−π, 0) gives the elbow-up branch (the paper's),
    s ∈ (0, π) elbow down.
    """
    require(math.isfinite(float(s)), f"the fiber coordinate must be finite, got {s}")
    return _points(_geometry(arm, task.start_point), np.array([float(s)]))[0]


def fiber_coordinate(arm: Arm, task: Task, theta0: ArrayLike) -> float:
    """The fiber coordinate s ∈ (−π, π] of a start configuration θ(t₀) (inverse of :func:`start_on_fiber`).

    Angles are compared modulo 2π.

    Raises:
        RedundancyError: If θ0 does not have 3 finite angles, its tip misses the
            start point, or it is not on the fiber to :data:`ON_FIBER_TOLERANCE`.
    """
    geo = _geometry(arm, task.start_point)
    th = as_finite_vector(theta0, "θ(t₀)", length=3)
    miss = float(np.linalg.norm(arm.tip(th) - geo.x))
    require(
        miss <= ON_FIBER_TOLERANCE * float(arm.lengths.sum()),
        f"θ(t₀) = {np.round(th, 6).tolist()} is not on the fiber of the start point: its tip is {miss:.3g} away "
        f"from ({geo.x[0]:g}, {geo.x[1]:g})",
    )
    s = float(_coordinates(geo, th[None, :])[0])
    back = _points(geo, np.array([s]))[0]
    gap = float(np.max(np.abs(wrap_angle(th - back))))
    if gap > ON_FIBER_TOLERANCE:
        raise RedundancyError(
            f"θ(t₀) = {np.round(th, 6).tolist()} is not on the fiber of the start point: the fiber point at "
            f"s = {s:.6g} differs by {gap:.3g} rad"
        )
    return s
