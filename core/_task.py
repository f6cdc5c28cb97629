"""Cyclic tasks x(t), t ∈ [t₀, t₁] = [0, 1]: the circle of eq. (24) and every other closed path.

Every task is one truncated Fourier series in the path parameter u,

    x(u) = c + Σ_{k=1..K} (a_k cos 2πku + b_k sin 2πku),

traced with a time law u = s(t), s(0) = 0, s(1) = 1:

* ``constant``: s(t) = t, the parameter runs uniformly;
* ``rest-to-rest``: the cycloidal law s(t) = t − sin(2πt)/2π, with ṡ = 1 − cos 2πt and
  s̈ = 2π sin 2πt, so ẋ = ẍ = 0 at t₀ and t₁ (the path starts and stops at rest). It is C∞
  and s(t + 1) = s(t) + 1, so repeated periods join smoothly.

ẋ = x'(u)ṡ and ẍ = x''(u)ṡ² + x'(u)s̈ are analytic. Circles and ellipses have K = 1,
Gerono's figure-eight K = 2, a Lissajous curve K = max(P, Q), a path read from a csv
file the fewest harmonics that fit it (see :meth:`Task.from_csv`). The compiled kernel
evaluates the same series from one flat array (:meth:`Task.kernel_parameters`).

Phase and direction. PHASE is the angle of the start point x(t₀) seen from the centre;
the default π puts it at (CX − R, CY), as in eq. (24). Every family is traced in its
positive sense (a circle counter-clockwise) unless ``clockwise``, which reverses the
parameter: x(u) → x(−u), the same start point.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from ._arm import Arm
from ._common import TWO_PI
from ._errors import RedundancyError, require

FloatArray = NDArray[np.float64]

RADIUS_FLOOR = 1e-3
"""Smallest R relative to the arm's reach. θ̇ scales with R/reach and the periodicity
error E roughly with its square, so a smaller circle closes to the search tolerance
(E < 1e-8) at any μ: with the paper's arm, R = 1e-4 "converges" at μ₀ = 0 without a
single update, while R = 1e-2 (R/reach = 1.3e-3) takes eight. For other paths the
size is the largest distance of x(u) from its centre c."""

TIME_LAWS: tuple[str, ...] = ("constant", "rest-to-rest")
"""Names of the time laws u = s(t)."""
FAMILIES: tuple[str, ...] = ("circle", "ellipse", "figure8", "lissajous", "csv")
"""Task families of :meth:`Task.from_spec`."""
HARMONICS_MAX = 64
"""Most harmonics K of a task (Lissajous max(P, Q), a csv fit): each costs ~4 % of a shot of the 3R arm."""
CSV_MAX_BYTES = 2_000_000
"""Largest csv task file read (bytes)."""
CSV_MAX_ROWS = 100_000
"""Most data rows of a csv task file."""
CSV_MIN_ROWS = 8
"""Fewest data rows of a csv task file (the last repeats the first)."""
FIT_TOLERANCE = 1e-9
"""A csv path is fitted by the fewest harmonics whose largest residual at the rows is ≤ this × the path's size."""
UNIFORM_TOLERANCE = 1e-6
"""Largest deviation of a csv t step from the mean step, relative to it."""
GRID_PER_HARMONIC = 256
"""Grid cells per harmonic (plus 1024) on which the geometry brackets the roots it refines."""


def _shortest(v: float) -> str:
    """The shortest text that reads back as ``v`` ('6', '0.79', '3.141592653589793')."""
    text = repr(float(v))
    return text[:-2] if text.endswith(".0") else text


def _cos_sin(angle: float) -> tuple[float, float]:
    """(cos, sin) of an angle, exact at multiples of π/2 (so the default phase π gives exact coefficients)."""
    q = angle / (0.5 * math.pi)
    if q == round(q):
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[round(q) % 4]
    return math.cos(angle), math.sin(angle)


def _finite(values: tuple[float, ...], what: str) -> None:
    bad = [v for v in values if not math.isfinite(v)]
    require(not bad, f"{what}: every number must be finite, got {bad[0]!r}" if bad else "")


@dataclasses.dataclass(frozen=True, kw_only=True)
class Task:
    """A closed path x(u) = c + Σ (a_k cos 2πku + b_k sin 2πku) traced by the time law u = s(t).

    Build with :meth:`from_spec`, :meth:`circle`, :meth:`ellipse`, :meth:`figure8`,
    :meth:`lissajous` or :meth:`from_csv` (or :class:`CircleTask` for eq. 24's circle).
    """

    family: str
    """One of :data:`FAMILIES`."""
    parameters: tuple[tuple[str, float], ...]
    """The family's parameters as given (name, value), e.g. (("CX", 6.0), ("CY", 0.0), ("R", 1.0), ("PHASE", π))."""
    offset: tuple[float, float]
    """c, the mean of the path over u."""
    coefficients: tuple[float, ...]
    """(a_kx, a_ky, b_kx, b_ky) for k = 1..K, flattened (direction already applied)."""
    time_law: str = "constant"
    """``"constant"`` (s = t) or ``"rest-to-rest"`` (s = t − sin(2πt)/2π)."""
    clockwise: bool = False
    """Whether the family's sense is reversed (x(u) → x(−u))."""
    source: str | None = None
    """The csv file a ``csv`` task was read from."""
    fit_residual: float | None = None
    """Largest distance of a csv fit from the file's rows (None for the analytic families)."""
    t0: float = 0.0
    """Initial time t₀."""
    t1: float = 1.0
    """Final time t₁ (the period is t₁ − t₀ = 1)."""

    # ----------------------------------------------------------------- builders
    @classmethod
    def _make(
        cls,
        family: str,
        parameters: dict[str, float],
        offset: tuple[float, float],
        harmonics: list[tuple[float, float, float, float]],
        *,
        time_law: str,
        clockwise: bool,
        **extra: Any,
    ) -> Task:
        require(time_law in TIME_LAWS, f"the time law must be one of {', '.join(TIME_LAWS)}, got {time_law!r}")
        require(1 <= len(harmonics) <= HARMONICS_MAX, f"a task has 1 to {HARMONICS_MAX} harmonics, got {len(harmonics)}")
        flat: list[float] = []
        for ax, ay, bx, by in harmonics:
            flat += [ax, ay, -bx if clockwise else bx, -by if clockwise else by]
        return cls(
            family=family,
            parameters=tuple((k, float(v)) for k, v in parameters.items()),
            offset=(float(offset[0]), float(offset[1])),
            coefficients=tuple(float(v) + 0.0 for v in flat),
            time_law=time_law,
            clockwise=bool(clockwise),
            **extra,
        )

    @classmethod
    def circle(
        cls, cx: float, cy: float, radius: float, phase: float = math.pi, *, time_law: str = "constant", clockwise: bool = False
    ) -> Task:
        """x(u) = c + R(cos(2πu + PHASE), sin(2πu + PHASE)); start at c + R(cos PHASE, sin PHASE)."""
        _finite((cx, cy, radius, phase), "circle:CX,CY,R,PHASE")
        require(radius > 0, f"the radius R must be positive, got {radius:g}")
        c, s = _cos_sin(phase)
        params = {"CX": cx, "CY": cy, "R": radius, "PHASE": phase}
        return cls._make(
            "circle",
            params,
            (cx, cy),
            [(radius * c, radius * s, -radius * s, radius * c)],
            time_law=time_law,
            clockwise=clockwise,
        )

    @classmethod
    def ellipse(
        cls,
        cx: float,
        cy: float,
        a: float,
        b: float,
        tilt: float = 0.0,
        phase: float = math.pi,
        *,
        time_law: str = "constant",
        clockwise: bool = False,
    ) -> Task:
        """Semi-axes A (along the direction TILT) and B; the start is where the ray from the centre
        at the angle PHASE meets the ellipse. x(u) = c + Rot(TILT)(A cos(2πu + ψ), B sin(2πu + ψ))
        with ψ the eccentric anomaly of that point."""
        _finite((cx, cy, a, b, tilt, phase), "ellipse:CX,CY,A,B,TILT,PHASE")
        require(a > 0 and b > 0, f"the semi-axes A and B must be positive, got A={a:g}, B={b:g}")
        cb, sb = _cos_sin(phase - tilt)  # the ray's direction in the ellipse's frame
        psi = math.atan2(a * sb, b * cb)
        cp, sp = (cb, sb) if a == b else _cos_sin(psi)
        ct, st = _cos_sin(tilt)
        # in the ellipse's frame: a = (A cos ψ, B sin ψ), b = (−A sin ψ, B cos ψ); then rotated by TILT
        ex, ey = a * cp, b * sp
        fx, fy = -a * sp, b * cp
        harmonic = (ct * ex - st * ey, st * ex + ct * ey, ct * fx - st * fy, st * fx + ct * fy)
        params = {"CX": cx, "CY": cy, "A": a, "B": b, "TILT": tilt, "PHASE": phase}
        return cls._make("ellipse", params, (cx, cy), [harmonic], time_law=time_law, clockwise=clockwise)

    @classmethod
    def lissajous(
        cls,
        cx: float,
        cy: float,
        a: float,
        b: float,
        p: int,
        q: int,
        delta: float = 0.0,
        *,
        time_law: str = "constant",
        clockwise: bool = False,
        family: str = "lissajous",
    ) -> Task:
        """x(u) = (CX − A cos(2πPu + DELTA), CY − B sin(2πQu)), P and Q positive whole numbers.

        P = Q = 1, DELTA = 0 is the circle (A = B) or ellipse from (CX − A, CY), counter-clockwise;
        P = 1, Q = 2 is Gerono's figure-eight (:meth:`figure8`).
        """
        _finite((cx, cy, a, b, float(p), float(q), delta), "lissajous:CX,CY,A,B,P,Q,DELTA")
        require(a > 0 and b > 0, f"the amplitudes A and B must be positive, got A={a:g}, B={b:g}")
        for name, v in (("P", p), ("Q", q)):
            require(
                float(v) == round(float(v)) and 1 <= v <= HARMONICS_MAX,
                f"the frequency {name} must be a whole number from 1 to {HARMONICS_MAX}, got {v:g}",
            )
        p, q = round(float(p)), round(float(q))
        harmonics = [[0.0, 0.0, 0.0, 0.0] for _ in range(max(p, q))]
        cd, sd = _cos_sin(delta)
        harmonics[p - 1][0] += -a * cd  # −A cos(2πPu + δ) = −A cos δ cos 2πPu + A sin δ sin 2πPu
        harmonics[p - 1][2] += a * sd
        harmonics[q - 1][3] += -b
        params = {"CX": cx, "CY": cy, "A": a, "B": b} if family == "figure8" else {
            "CX": cx, "CY": cy, "A": a, "B": b, "P": p, "Q": q, "DELTA": delta,
        }  # fmt: skip
        return cls._make(family, params, (cx, cy), [tuple(h) for h in harmonics], time_law=time_law, clockwise=clockwise)  # type: ignore[misc]

    @classmethod
    def figure8(cls, cx: float, cy: float, a: float, b: float, *, time_law: str = "constant", clockwise: bool = False) -> Task:
        """Gerono's lemniscate x(u) = (CX − A cos 2πu, CY − B sin 4πu): half-width A, half-height B, crossing at
        the centre, from (CX − A, CY) round the left lobe counter-clockwise and the right one clockwise."""
        return cls.lissajous(cx, cy, a, b, 1, 2, 0.0, time_law=time_law, clockwise=clockwise, family="figure8")

    @classmethod
    def from_csv(
        cls,
        path: str,
        *,
        time_law: str = "constant",
        clockwise: bool = False,
        max_bytes: int = CSV_MAX_BYTES,
        max_rows: int = CSV_MAX_ROWS,
    ) -> Task:
        """A closed path read from a csv file and fitted by a truncated Fourier series.

        Format: one point a row, ``x,y`` or ``t,x,y`` (commas or white space), equally spaced in
        the path parameter (``t``, if given, must be uniform); blank lines and lines starting with
        ``#`` are skipped, and one header row of names (``x,y`` / ``t,x,y``) is allowed. The last row
        must repeat the first (the path closes). At least :data:`CSV_MIN_ROWS` and at most
        ``max_rows`` rows, at most ``max_bytes`` bytes. The rows are numbers read by ``float``
        (never evaluated). The fit uses the fewest harmonics K ≤ :data:`HARMONICS_MAX` whose
        largest residual at the rows is ≤ :data:`FIT_TOLERANCE` × the path's size; K and the
        residual are reported (``parameters``, ``fit_residual``).
        """
        name = os.path.basename(path)
        try:
            size = os.path.getsize(path)
        except OSError as exc:
            raise RedundancyError(f"csv task: cannot read {path!r}: {exc.strerror or exc}") from None
        require(size <= max_bytes, f"csv task {name}: the file has {size} bytes, more than the limit of {max_bytes} bytes")
        try:
            with open(path, encoding="utf-8") as fh:
                text = fh.read(max_bytes + 1)
        except (OSError, UnicodeDecodeError) as exc:
            raise RedundancyError(f"csv task {name}: cannot read the file as text: {exc}") from None
        return cls._fit_rows(_parse_rows(text, name, max_rows), name, path, time_law=time_law, clockwise=clockwise)

    @classmethod
    def from_csv_text(cls, text: str, *, name: str = "upload.csv", time_law: str = "constant", clockwise: bool = False,
                      max_bytes: int = CSV_MAX_BYTES, max_rows: int = CSV_MAX_ROWS) -> Task:  # fmt: skip
        """As :meth:`from_csv` from the file's text (a dashboard upload)."""
        require(len(text.encode("utf-8")) <= max_bytes, f"csv task {name}: more than the limit of {max_bytes} bytes")
        return cls._fit_rows(_parse_rows(text, name, max_rows), name, name, time_law=time_law, clockwise=clockwise)

    @classmethod
    def _fit_rows(cls, rows: FloatArray, name: str, source: str, *, time_law: str, clockwise: bool) -> Task:
        if rows.shape[1] == 3:
            t = rows[:, 0]
            dt = np.diff(t)
            require(bool(np.all(dt > 0)), f"csv task {name}: t must increase from row to row")
            mean = float(dt.mean())
            worst = int(np.argmax(np.abs(dt - mean)))
            require(
                abs(dt[worst] - mean) <= UNIFORM_TOLERANCE * mean,
                f"csv task {name}: t is not uniform: the step after row {worst + 1} is {dt[worst]:.9g}, the mean step "
                f"{mean:.9g} (allowed deviation {UNIFORM_TOLERANCE:g} of it)",
            )
            rows = rows[:, 1:]
        pts = rows[:-1]
        n = pts.shape[0]
        centre = pts.mean(axis=0)
        extent = float(np.max(np.linalg.norm(pts - centre, axis=1)))
        require(extent > 0, f"csv task {name}: all rows are the same point")
        gap = float(np.linalg.norm(rows[-1] - rows[0]))
        require(
            gap <= FIT_TOLERANCE * extent,
            f"csv task {name}: the path does not close: the last row is {gap:.3g} from the first "
            f"(it must repeat it, to {FIT_TOLERANCE:g} × the path's size {extent:.6g})",
        )
        spectrum = np.fft.rfft(pts, axis=0) / n
        kmax = min(HARMONICS_MAX, (n - 1) // 2)
        u = np.arange(n) / n
        fit = np.broadcast_to(spectrum[0].real, pts.shape).copy()
        target = FIT_TOLERANCE * extent
        harmonics: list[tuple[float, float, float, float]] = []
        residual = math.inf
        for k in range(1, kmax + 1):
            a = 2.0 * spectrum[k].real
            b = -2.0 * spectrum[k].imag
            harmonics.append((float(a[0]), float(a[1]), float(b[0]), float(b[1])))
            fit += np.cos(TWO_PI * k * u)[:, None] * a + np.sin(TWO_PI * k * u)[:, None] * b
            residual = float(np.max(np.linalg.norm(fit - pts, axis=1)))
            if residual <= target:
                break
        require(
            residual <= target,
            f"csv task {name}: {kmax} harmonics fit the path only to {residual:.3g} (needed: {FIT_TOLERANCE:g} × its "
            f"size {extent:.6g} = {target:.3g}); give a smoother path or more rows",
        )
        c = spectrum[0].real
        params = {"rows": float(rows.shape[0]), "harmonics": float(len(harmonics)), "residual": residual}
        return cls._make(
            "csv", params, (float(c[0]), float(c[1])), harmonics, time_law=time_law, clockwise=clockwise,
            source=source, fit_residual=residual,
        )  # fmt: skip

    @classmethod
    def from_spec(cls, spec: str, *, time_law: str = "constant", clockwise: bool = False, **csv_limits: int) -> Task:
        """Parse ``circle:CX,CY,R[,PHASE]``, ``ellipse:CX,CY,A,B[,TILT[,PHASE]]``, ``figure8:CX,CY,A,B``,
        ``lissajous:CX,CY,A,B,P,Q[,DELTA]`` or ``csv:PATH`` (angles in radians)."""
        family, sep, rest = spec.partition(":")
        family = family.strip().lower()
        require(
            sep == ":" and family in FAMILIES,
            f"a task is FAMILY:PARAMETERS with FAMILY one of {', '.join(FAMILIES)}, got {spec[:60]!r}",
        )
        law = {"time_law": time_law, "clockwise": clockwise}
        if family == "csv":
            require(rest.strip() != "", "csv task: give the file as csv:PATH")
            return cls.from_csv(rest.strip(), **law, **csv_limits)  # type: ignore[arg-type]
        try:
            values = [float(v) for v in rest.split(",")]
        except ValueError:
            raise RedundancyError(f"{family} task: cannot read {rest[:60]!r} as comma-separated numbers") from None
        arity = {"circle": (3, 4), "ellipse": (4, 6), "figure8": (4, 4), "lissajous": (6, 7)}[family]
        usage = {
            "circle": "circle:CX,CY,R[,PHASE]",
            "ellipse": "ellipse:CX,CY,A,B[,TILT[,PHASE]]",
            "figure8": "figure8:CX,CY,A,B",
            "lissajous": "lissajous:CX,CY,A,B,P,Q[,DELTA]",
        }[family]
        require(arity[0] <= len(values) <= arity[1], f"{usage} takes {arity[0]} to {arity[1]} numbers, got {len(values)}")
        _finite(tuple(values), usage)
        if family == "circle":
            return cls.circle(*values, **law)  # type: ignore[arg-type]
        if family == "ellipse":
            return cls.ellipse(*values, **law)  # type: ignore[arg-type]
        if family == "figure8":
            return cls.figure8(*values, **law)  # type: ignore[arg-type]
        return cls.lissajous(*values[:4], values[4], values[5], *values[6:], **law)  # type: ignore[arg-type]

    # ------------------------------------------------------------ the series
    @property
    def harmonics(self) -> int:
        """K, the number of harmonics."""
        return len(self.coefficients) // 4

    @property
    def period(self) -> float:
        """t₁ − t₀ (= 1)."""
        return self.t1 - self.t0

    @functools.cached_property
    def _ab(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        coef = np.asarray(self.coefficients, dtype=float).reshape(-1, 4)
        return coef[:, 0:2], coef[:, 2:4], np.arange(1, coef.shape[0] + 1, dtype=float)

    def path(self, u: ArrayLike, order: int = 0) -> FloatArray:
        """x(u) (order 0), x'(u) (1) or x''(u) (2), shape (..., 2)."""
        a, b, k = self._ab
        uu = np.asarray(u, dtype=float)
        w = TWO_PI * k
        arg = uu[..., None] * w
        c, s = np.cos(arg), np.sin(arg)
        if order == 0:
            return np.asarray(self.offset) + c @ a + s @ b
        if order == 1:
            return (c * w) @ b - (s * w) @ a
        return -(c * w * w) @ a - (s * w * w) @ b

    def time_law_terms(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(s(t), ṡ(t), s̈(t)) of the time law."""
        tt = np.asarray(t, dtype=float) - self.t0
        if self.time_law == "constant":
            return tt, np.ones_like(tt), np.zeros_like(tt)
        a = TWO_PI * tt
        return tt - np.sin(a) / TWO_PI, 1.0 - np.cos(a), TWO_PI * np.sin(a)

    def position(self, t: ArrayLike) -> FloatArray:
        """x(t), shape (..., 2)."""
        return self.path(self.time_law_terms(t)[0])

    def velocity(self, t: ArrayLike) -> FloatArray:
        """ẋ(t) = x'(u)ṡ, shape (..., 2)."""
        u, sd, _ = self.time_law_terms(t)
        return self.path(u, 1) * np.asarray(sd)[..., None]

    def acceleration(self, t: ArrayLike) -> FloatArray:
        """ẍ(t) = x''(u)ṡ² + x'(u)s̈, shape (..., 2)."""
        u, sd, sdd = self.time_law_terms(t)
        sd, sdd = np.asarray(sd)[..., None], np.asarray(sdd)[..., None]
        return self.path(u, 2) * sd * sd + self.path(u, 1) * sdd

    @property
    def start_point(self) -> FloatArray:
        """x(t₀)."""
        return self.position(self.t0)

    def kernel_parameters(self) -> FloatArray:
        """The task as the compiled kernel reads it (``core._kernel.task_point``), shape (4 + 12K,):

        [K, law (0 constant, 1 rest-to-rest), c_x, c_y, then per k the coefficients (x, y of cos 2πku,
        x, y of sin 2πku) of x(u), then those of x'(u), then those of x''(u)].
        """
        return _kernel_parameters(self.coefficients, self.offset, self.time_law).copy()

    # ----------------------------------------------------------- description
    def spec(self) -> str:
        """The ``--task`` text of this task (without the time law and direction)."""
        if self.family == "csv":
            return f"csv:{self.source}"
        values = list(self.parameters)
        defaults = {"PHASE": math.pi, "TILT": 0.0, "DELTA": 0.0}
        while values and values[-1][0] in defaults and values[-1][1] == defaults[values[-1][0]]:
            values.pop()  # trailing defaults are left out (so the text reads back exactly)
        return f"{self.family}:" + ",".join(_shortest(v) for _, v in values)

    def describe(self) -> str:
        """One line: family, parameters, time law and direction."""
        if self.family == "csv":
            many = "harmonic" if self.harmonics == 1 else "harmonics"
            text = f"csv:{os.path.basename(self.source or '')} ({self.harmonics} {many}, residual {self.fit_residual:.2g})"
        else:
            text = self.spec()
        extra = [w for w, on in (("clockwise", self.clockwise), ("rest-to-rest", self.time_law != "constant")) if on]
        return text + (f" ({', '.join(extra)})" if extra else "")

    def to_json(self) -> dict[str, Any]:
        """The ``task`` object of the CLI's ``--json`` outputs."""
        out: dict[str, Any] = {
            "family": self.family,
            "parameters": {k: (int(v) if k in ("P", "Q", "rows", "harmonics") else v) for k, v in self.parameters},
            "harmonics": self.harmonics,
            "time_law": self.time_law,
            "direction": "clockwise" if self.clockwise else "counter-clockwise",
            "start_point": [float(v) + 0.0 for v in self.start_point],
        }
        if self.family == "csv":
            out["source"] = self.source
            out["fit_residual"] = self.fit_residual
        return out

    # -------------------------------------------------------------- geometry
    @functools.cached_property
    def _geometry(self) -> _PathGeometry:
        return _PathGeometry.of(self)

    @property
    def size(self) -> float:
        """Largest distance of the path from its centre c."""
        return self._geometry.size

    def distance_range(self) -> tuple[float, float]:
        """Smallest and largest |x(t)| over the path (the extremes refined to ~1e-13 in u)."""
        g = self._geometry
        return g.near, g.far

    def time_of(self, u: float) -> float:
        """The t with s(t) = u (u in [0, 1])."""
        if self.time_law == "constant":
            return self.t0 + u
        if u <= 0.0 or u >= 1.0:
            return self.t0 + min(max(u, 0.0), 1.0)
        return self.t0 + float(brentq(lambda t: t - math.sin(TWO_PI * t) / TWO_PI - u, 0.0, 1.0, xtol=1e-14))

    def first_time_at_distance(self, d: float) -> float:
        """The first t with |x(t)| = d (root of |x(t)|² − d², bracketed on a fine grid and refined by brentq);
        where the path never reaches d, the t of its closest approach to d."""
        u = self._geometry.first_crossing(d)
        return self.time_of(u)

    def crossings(self, d: float) -> list[float]:
        """Every t in [t₀, t₁) where |x(t)| passes d (sorted)."""
        return [self.time_of(u) for u in self._geometry.crossings(d)]

    def check_workspace(self, arm: Arm, *, margin: float = 1e-6) -> None:
        """Raise unless the path fits the arm: its size ≥ :data:`RADIUS_FLOOR` × reach and the whole
        path inside the annular workspace, ``margin`` away from its edges. The message says at which t
        the path first leaves the workspace (computed by root-finding, not sampled)."""
        inner, outer = arm.reach
        label = f"the path {self.describe()}"
        floor = RADIUS_FLOOR * outer
        require(
            self.size >= floor,
            f"{label} has size {self.size:g} (its largest distance from its centre), below {RADIUS_FLOOR:g} of the "
            f"arm's reach {outer:g} (≥ {floor:g}): so small a path meets the closure tolerance at almost any μ",
        )
        near, far = self.distance_range()
        g = self._geometry
        require(
            far < outer,
            f"{label} leaves the workspace of reach {outer:g}: |x(t)| reaches {outer:g} first at "
            f"t = {self.first_time_at_distance(outer):.4f} (its farthest point is {far:g} from the base)",
        )
        require(
            far < outer - margin,
            f"{label} comes within {margin:g} of the edge of the workspace (reach {outer:g}): its farthest "
            f"point, at t = {self.time_of(g.u_far):.4f}, is {far:.9g} from the base",
        )
        require(
            inner == 0.0 or near > inner,
            f"{label} enters the unreachable disc of radius {inner:g} around the base, "
            f"first at t = {self.first_time_at_distance(inner):.4f}",
        )
        require(
            inner == 0.0 or near > inner + margin,
            f"{label} comes within {margin:g} of the unreachable disc of radius {inner:g} around the base: "
            f"its nearest point, at t = {self.time_of(g.u_near):.4f}, is {near:.9g} from the base",
        )

    def base_winding(self) -> int:
        """How many times the path winds counter-clockwise round the arm's base (the origin)."""
        return self._geometry.winding


@functools.lru_cache(maxsize=256)
def _kernel_parameters(coefficients: tuple[float, ...], offset: tuple[float, float], time_law: str) -> FloatArray:
    K = len(coefficients) // 4
    out = np.zeros(4 + 12 * K)
    out[0] = K
    out[1] = TIME_LAWS.index(time_law)
    out[2], out[3] = offset
    for j in range(K):
        ax, ay, bx, by = coefficients[4 * j : 4 * j + 4]
        w = TWO_PI * (j + 1)
        w2 = w * w
        out[4 + 4 * j : 8 + 4 * j] = (ax, ay, bx, by)
        out[4 + 4 * K + 4 * j : 8 + 4 * K + 4 * j] = (w * bx, w * by, -(w * ax), -(w * ay))  # x'(u)
        out[4 + 8 * K + 4 * j : 8 + 8 * K + 4 * j] = (-(w2 * ax), -(w2 * ay), -(w2 * bx), -(w2 * by))  # x''(u)
    return out


def _parse_rows(text: str, name: str, max_rows: int) -> FloatArray:
    """The numeric rows of a csv task file, shape (N, 2 or 3)."""
    rows: list[list[float]] = []
    header_seen = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f for f in line.replace(",", " ").replace(";", " ").split()]
        if not rows and not header_seen and all(f.strip("\"'").lower() in ("t", "x", "y", "u") for f in fields):
            header_seen = True
            continue
        require(len(fields) in (2, 3), f"csv task {name}: line {number} has {len(fields)} fields, expected x,y or t,x,y")
        try:
            values = [float(f) for f in fields]
        except ValueError:
            bad = next(f for f in fields if not _is_number(f))
            raise RedundancyError(f"csv task {name}: line {number}: {bad[:30]!r} is not a number") from None
        require(all(math.isfinite(v) for v in values), f"csv task {name}: line {number} holds a non-finite number")
        if rows and len(values) != len(rows[0]):
            raise RedundancyError(f"csv task {name}: line {number} has {len(values)} fields, the first row {len(rows[0])}")
        rows.append(values)
        require(len(rows) <= max_rows, f"csv task {name}: more than the limit of {max_rows} rows")
    require(len(rows) >= CSV_MIN_ROWS, f"csv task {name}: {len(rows)} rows, at least {CSV_MIN_ROWS} are needed "
            "(the last repeating the first)")  # fmt: skip
    return np.asarray(rows, dtype=float)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@dataclasses.dataclass(frozen=True)
class _PathGeometry:
    """|x(u)|² on a fine grid with its critical points refined: the breakpoints of every root search."""

    task: Task
    """The task (its path x(u))."""
    cells: int
    """Grid cells over u ∈ [0, 1]."""
    u: FloatArray
    """Breakpoints, increasing, from 0 to 1: the grid and the refined critical points of |x(u)|²."""
    g: FloatArray
    """|x(u)|² at the breakpoints."""
    size: float
    """Largest |x(u) − c|."""
    near: float
    """min |x(u)|."""
    far: float
    """max |x(u)|."""
    u_near: float
    """Where |x| is smallest."""
    u_far: float
    """Where |x| is largest."""
    winding: int
    """Turns of x(u) round the origin over one period."""

    @classmethod
    def of(cls, task: Task) -> _PathGeometry:
        cells = GRID_PER_HARMONIC * task.harmonics + 1024
        u = np.linspace(0.0, 1.0, cells + 1)
        x, xp = task.path(u), task.path(u, 1)
        h = np.einsum("ij,ij->i", x, xp)  # ½ d|x|²/du
        c = np.asarray(task.offset)

        def dot(v: float) -> float:
            return float(task.path(v) @ task.path(v, 1))

        crit = [float(brentq(dot, u[i], u[i + 1], xtol=1e-15)) for i in np.flatnonzero(h[:-1] * h[1:] < 0)]
        crit += [float(u[i]) for i in np.flatnonzero(h == 0.0)]
        # |x − c|'s extremes for the size, the same way
        hc = np.einsum("ij,ij->i", x - c, xp)
        sizes = np.linalg.norm(x - c, axis=1)
        size = float(sizes.max())
        for i in np.flatnonzero(hc[:-1] * hc[1:] < 0):
            v = float(brentq(lambda w: float((task.path(w) - c) @ task.path(w, 1)), u[i], u[i + 1], xtol=1e-15))
            size = max(size, float(np.linalg.norm(task.path(v) - c)))
        allu = np.unique(np.concatenate([u, np.asarray(crit, dtype=float)]))
        pts = task.path(allu)
        g = np.einsum("ij,ij->i", pts, pts)
        i_near, i_far = int(np.argmin(g)), int(np.argmax(g))
        angle = np.unwrap(np.arctan2(pts[:, 1], pts[:, 0]))
        return cls(
            task=task, cells=cells, u=allu, g=g, size=size,
            near=math.sqrt(float(g[i_near])), far=math.sqrt(float(g[i_far])),
            u_near=float(allu[i_near]), u_far=float(allu[i_far]),
            winding=round(float(angle[-1] - angle[0]) / TWO_PI) if float(g.min()) > 0 else 0,
        )  # fmt: skip

    def _root(self, d: float, i: int) -> float:
        d2 = d * d
        task = self.task

        def f(v: float) -> float:
            p = task.path(v)
            return float(p @ p) - d2

        return float(brentq(f, self.u[i], self.u[i + 1], xtol=1e-15))

    def crossings(self, d: float) -> list[float]:
        """Every u in [0, 1) where |x(u)| − d changes sign (or touches 0 at a breakpoint)."""
        f = self.g - d * d
        out = []
        for i in range(len(self.u) - 1):
            if f[i] == 0.0:
                out.append(float(self.u[i]))
            elif f[i] * f[i + 1] < 0:
                out.append(self._root(d, i))
        return out

    def first_crossing(self, d: float) -> float:
        """The first u with |x(u)| = d, or where |x(u)| comes closest to d."""
        found = self.crossings(d)
        if found:
            return found[0]
        return float(self.u[int(np.argmin(np.abs(self.g - d * d)))])


@dataclasses.dataclass(frozen=True, kw_only=True)
class CircleTask(Task):
    """x(t) = (−R cos 2πt + C, −R sin 2πt), t ∈ [t₀, t₁] = [0, 1] (eq. 24).

    Counter-clockwise from the start point (C − R, 0), one turn per unit time: the
    ``circle:C,0,R`` task with phase π and the constant time law, with the closed forms
    of eq. (24) for its geometry. Build with :meth:`create`.
    """

    radius: float
    """Circle radius R (> 0)."""
    center: float
    """x-coordinate C of the circle's centre (the centre is (C, 0))."""

    @classmethod
    def create(cls, radius: float, center: float) -> CircleTask:  # type: ignore[override]
        """Validated task (R > 0, finite numbers)."""
        require(math.isfinite(radius) and math.isfinite(center), f"R and C must be finite, got R={radius}, C={center}")
        require(radius > 0, f"the radius R must be positive, got {radius}")
        r, c = float(radius), float(center)
        return cls(
            family="circle",
            parameters=(("CX", c), ("CY", 0.0), ("R", r), ("PHASE", math.pi)),
            offset=(c, 0.0),
            coefficients=(-r, 0.0, -0.0, -r),
            radius=r,
            center=c,
        )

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

    @property
    def size(self) -> float:
        """R."""
        return self.radius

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

    def base_winding(self) -> int:
        """1 if the circle goes round the base (|C| < R), else 0."""
        return 1 if abs(self.center) < self.radius else 0

    def describe(self) -> str:
        """``circle:C,0,R`` (R and C of eq. 24)."""
        return f"circle:{_shortest(self.center)},0,{_shortest(self.radius)}"

    def spec(self) -> str:
        """The ``--task`` text of this circle."""
        return f"circle:{_shortest(self.center)},0,{_shortest(self.radius)}"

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


def as_circle(task: Task, what: str) -> CircleTask:
    """``task`` if it is eq. (24)'s x-axis circle, else a RedundancyError naming ``what`` needs one."""
    require(isinstance(task, CircleTask), f"{what} needs the circle task about (C, 0) (--radius/--center), not {task.describe()}")
    return task  # type: ignore[return-value]
