"""What a session asks for (inputs) and what it has found (solutions), with its JSON form.

Inputs are small frozen dataclasses: a GUI callback builds a new one and submits it,
the worker computes from it. :func:`session_to_json` / :func:`session_from_json`
save and load a session; loading validates everything and never trusts numbers it
could recompute (solutions are re-solved from their μ_f).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from redundancy_lab.core import COSTS, METHODS, PAPER, SearchResult

from .. import figures

FloatArray = NDArray[np.float64]

StartMode = Literal["theta1", "fiber", "theta0"]
SESSION_FORMAT = "redundancy-lab-session"
"""The ``format`` field of a session file."""
SESSION_VERSION = 1
"""The ``version`` field of a session file this code writes and reads."""
MAX_SESSION_BYTES = 1_000_000
"""Largest session file accepted for loading."""
MAX_SOLUTIONS = 24
"""Most solutions a session keeps (and loads)."""
TRAJECTORY_SAMPLES = 241
"""Samples per period of each solution's trajectory (phase portrait, playback, CSV)."""


@dataclasses.dataclass(frozen=True)
class Start:
    """How θ(t₀) is chosen; the tip is always put on the start point x(t₀)."""

    mode: StartMode = "theta1"
    """``theta1`` (θ₁ and the elbow branch), ``fiber`` (coordinate s) or ``theta0`` (typed, projected)."""
    theta1: float = PAPER.theta1_ab
    """θ₁ [rad] in mode ``theta1``."""
    elbow: str = "up"
    """``up`` (θ₃ < 0, the paper's) or ``down``, in mode ``theta1``."""
    s: float = -math.pi / 2
    """Fiber coordinate s ∈ (−π, π] in mode ``fiber``."""
    theta0: tuple[float, float, float] | None = None
    """The typed θ(t₀) [rad] in mode ``theta0`` (projected onto the start fiber)."""


@dataclasses.dataclass(frozen=True)
class Inputs:
    """Everything that defines the problem and its sweep."""

    radius: float = 1.0
    """Circle radius R."""
    center: float = 6.0
    """Circle centre (C, 0)."""
    lengths: tuple[float, float, float] = PAPER.lengths
    """Link lengths l₁, l₂, l₃."""
    masses: tuple[float, float, float] = PAPER.masses
    """Point masses at the distal link ends."""
    cost: str = "velocity"
    """``velocity`` (½‖θ̇‖²) or ``kinetic`` (½θ̇ᵀMθ̇)."""
    start: Start = Start()
    """How θ(t₀) is chosen."""
    samples: int = 1001
    """Samples of the E(μ), r(μ) sweep."""


@dataclasses.dataclass(frozen=True)
class SearchParams:
    """The inputs of one search for μ_f."""

    mu0: float = 0.0
    """Initial μ₀."""
    sigma: float = 0.5
    """Initial step factor σ ∈ (0, 1) of eq. (22)."""
    method: str = "paper"
    """``paper`` (eqs. 21–22) or ``newton``."""
    tol: float = 1e-8
    """Stop at E < tol."""
    max_iter: int = 200
    """Largest number of iterations."""


@dataclasses.dataclass(frozen=True)
class Found:
    """A solution of the current problem, with its trajectory over one period."""

    label: str
    """Stable name in this session (``S1``, ``S2``, …)."""
    result: SearchResult
    """The search that found (or re-found) it."""
    homotopy_class: int | None
    """Winding number of its joint loop; ``None`` when it could not be computed."""
    class_reason: str | None
    """Why the class is ``None`` (else ``None``)."""
    t: FloatArray
    """Sample times over one period, shape (T,)."""
    theta: FloatArray
    """θ(t), shape (T, n)."""
    origin: str
    """How it was found, e.g. ``search from μ₀ = 0``."""

    @property
    def mu(self) -> float:
        """μ_f (first component)."""
        return float(self.result.mu_f[0])

    @property
    def converged(self) -> bool:
        """Whether the cycle closes to the search's tolerance."""
        return self.result.converged

    def for_figures(self) -> figures.Solution:
        """The figure-side view of this solution."""
        shot = self.result.shot
        return figures.Solution(
            label=self.label,
            mu=self.mu,
            E=shot.E,
            r=shot.r,
            homotopy_class=self.homotopy_class,
            theta=self.theta,
            converged=self.converged,
        )

    def describe(self) -> str:
        """One line for the solutions list."""
        shot = self.result.shot
        return f"{self.label}: {figures.class_label(self.homotopy_class)}, μ_f={self.mu:.6g}, r={shot.r:.5g}"


class SessionFileError(ValueError):
    """A session file that cannot be loaded; the message says why."""


def _finite(value: Any, name: str, *, lo: float | None = None, hi: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SessionFileError(f"{name} must be a number, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v):
        raise SessionFileError(f"{name} must be finite, got {value!r}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise SessionFileError(f"{name} = {v:g} is outside [{lo:g}, {hi:g}]")
    return v


def _triple(value: Any, name: str, *, positive: bool) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise SessionFileError(f"{name} must be a list of 3 numbers")
    out = tuple(_finite(v, f"{name}[{i}]", lo=1e-6 if positive else -1e6, hi=1e6) for i, v in enumerate(value))
    return out  # type: ignore[return-value]


def _choice(value: Any, name: str, choices: Sequence[str]) -> str:
    if value not in choices:
        raise SessionFileError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return str(value)


def inputs_to_dict(inputs: Inputs) -> dict[str, Any]:
    """Plain-JSON form of :class:`Inputs`."""
    d = dataclasses.asdict(inputs)
    d["lengths"] = list(inputs.lengths)
    d["masses"] = list(inputs.masses)
    d["start"]["theta0"] = None if inputs.start.theta0 is None else list(inputs.start.theta0)
    return d


def inputs_from_dict(d: Any) -> Inputs:
    """Validated :class:`Inputs` from its JSON form (raises :class:`SessionFileError`)."""
    if not isinstance(d, Mapping):
        raise SessionFileError("inputs must be an object")
    start_d = d.get("start", {})
    if not isinstance(start_d, Mapping):
        raise SessionFileError("inputs.start must be an object")
    mode = _choice(start_d.get("mode", "theta1"), "inputs.start.mode", ("theta1", "fiber", "theta0"))
    theta0 = start_d.get("theta0")
    start = Start(
        mode=mode,  # type: ignore[arg-type]
        theta1=_finite(start_d.get("theta1", PAPER.theta1_ab), "inputs.start.theta1", lo=-100, hi=100),
        elbow=_choice(start_d.get("elbow", "up"), "inputs.start.elbow", ("up", "down")),
        s=_finite(start_d.get("s", -math.pi / 2), "inputs.start.s", lo=-100, hi=100),
        theta0=None if theta0 is None else _triple(theta0, "inputs.start.theta0", positive=False),
    )
    if mode == "theta0" and start.theta0 is None:
        raise SessionFileError("inputs.start.theta0 is needed in mode 'theta0'")
    samples = d.get("samples", 1001)
    if isinstance(samples, bool) or not isinstance(samples, int) or not 2 <= samples <= 20001:
        raise SessionFileError(f"inputs.samples must be an integer in [2, 20001], got {samples!r}")
    return Inputs(
        radius=_finite(d.get("radius"), "inputs.radius", lo=1e-6, hi=1e6),
        center=_finite(d.get("center"), "inputs.center", lo=-1e6, hi=1e6),
        lengths=_triple(d.get("lengths", list(PAPER.lengths)), "inputs.lengths", positive=True),
        masses=_triple(d.get("masses", list(PAPER.masses)), "inputs.masses", positive=True),
        cost=_choice(d.get("cost", "velocity"), "inputs.cost", COSTS),
        start=start,
        samples=samples,
    )


def search_from_dict(d: Any) -> SearchParams:
    """Validated :class:`SearchParams` from its JSON form."""
    if not isinstance(d, Mapping):
        raise SessionFileError("search must be an object")
    max_iter = d.get("max_iter", 200)
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or not 1 <= max_iter <= 10_000:
        raise SessionFileError(f"search.max_iter must be an integer in [1, 10000], got {max_iter!r}")
    sigma = _finite(d.get("sigma", 0.5), "search.sigma", lo=0.0, hi=1.0)
    if not 0.0 < sigma < 1.0:
        raise SessionFileError(f"search.sigma must lie in (0, 1), got {sigma:g}")
    tol = _finite(d.get("tol", 1e-8), "search.tol", lo=1e-15, hi=10.0)
    return SearchParams(
        mu0=_finite(d.get("mu0", 0.0), "search.mu0", lo=-1e6, hi=1e6),
        sigma=sigma,
        method=_choice(d.get("method", "paper"), "search.method", METHODS),
        tol=tol,
        max_iter=max_iter,
    )


def result_record(result: SearchResult) -> dict[str, Any]:
    """A search result as plain JSON (the ``solve --json`` keys that make sense here)."""
    shot = result.shot
    return {
        "mu_f": [float(v) for v in result.mu_f],
        "E": _num(shot.E),
        "r": _num(shot.r),
        "iterations": result.iterations,
        "status": result.status,
        "message": result.message,
        "shots": result.shots,
        "velocity_mismatch": _num(shot.velocity_mismatch),
        "min_singular_value": _num(shot.min_singular_value),
        "theta_dot0": [float(v) for v in shot.theta_dot0],
        "history": [
            {"k": h.k, "mu": [float(v) for v in h.mu], "H": _num(h.H), "sigma": h.sigma, "E": _num(h.E)} for h in result.history
        ],
    }


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(float(v)) else None


def session_to_json(
    inputs: Inputs,
    search: SearchParams,
    solutions: Sequence[Found],
    *,
    theta0: Sequence[float] | None,
    manipulability: float | None,
    last_search: SearchResult | None,
    selected: str | None,
    extra: Mapping[str, Any] | None = None,
) -> str:
    """The session file: inputs, search settings, solutions with classes and histories."""
    doc: dict[str, Any] = {
        "format": SESSION_FORMAT,
        "version": SESSION_VERSION,
        "inputs": inputs_to_dict(inputs),
        "search": dataclasses.asdict(search),
        "theta0": None if theta0 is None else [float(v) for v in theta0],
        "manipulability": manipulability,
        "selected": selected,
        "last_search": None if last_search is None else result_record(last_search),
        "solutions": [
            {
                "label": f.label,
                "origin": f.origin,
                "homotopy_class": f.homotopy_class,
                "class_reason": f.class_reason,
                **result_record(f.result),
            }
            for f in solutions
        ],
    }
    if extra:
        doc.update(extra)
    return json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False)


@dataclasses.dataclass(frozen=True)
class LoadedSession:
    """A validated session file: what to recompute."""

    inputs: Inputs
    """The problem's inputs."""
    search: SearchParams
    """The search settings."""
    solutions: tuple[tuple[str, float], ...]
    """(label, μ_f) of each saved solution, to be re-solved from μ_f."""
    selected: str | None
    """Label of the selected solution."""


def session_from_json(data: bytes | str) -> LoadedSession:
    """Validate a session file (size, JSON, format, version, every field) and read it.

    Raises:
        SessionFileError: With a message that says what is wrong.
    """
    raw = data.encode() if isinstance(data, str) else data
    if len(raw) > MAX_SESSION_BYTES:
        raise SessionFileError(f"the file has {len(raw):,} bytes; a session file may have at most {MAX_SESSION_BYTES:,}")
    try:
        doc = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise SessionFileError("the file is not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise SessionFileError(f"the file is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None
    if not isinstance(doc, dict) or doc.get("format") != SESSION_FORMAT:
        raise SessionFileError(f"not a redundancy-lab session file (its 'format' must be {SESSION_FORMAT!r})")
    if doc.get("version") != SESSION_VERSION:
        raise SessionFileError(
            f"unsupported session version {doc.get('version')!r} (this dashboard reads version {SESSION_VERSION})"
        )
    inputs = inputs_from_dict(doc.get("inputs"))
    search = search_from_dict(doc.get("search", {}))
    sols = doc.get("solutions", [])
    if not isinstance(sols, list):
        raise SessionFileError("solutions must be a list")
    if len(sols) > MAX_SOLUTIONS:
        raise SessionFileError(f"the file has {len(sols)} solutions; at most {MAX_SOLUTIONS} are kept")
    out: list[tuple[str, float]] = []
    for i, s in enumerate(sols):
        if not isinstance(s, Mapping):
            raise SessionFileError(f"solutions[{i}] must be an object")
        label = s.get("label")
        if not isinstance(label, str) or not 0 < len(label) <= 32:
            raise SessionFileError(f"solutions[{i}].label must be a short string")
        mu = s.get("mu_f")
        if not isinstance(mu, list) or len(mu) != 1:
            raise SessionFileError(f"solutions[{i}].mu_f must be a list of one number (3 links)")
        out.append((label, _finite(mu[0], f"solutions[{i}].mu_f[0]", lo=-1e6, hi=1e6)))
    selected = doc.get("selected")
    if selected is not None and not isinstance(selected, str):
        raise SessionFileError("selected must be a label or null")
    return LoadedSession(inputs=inputs, search=search, solutions=tuple(out), selected=selected)


def trajectories_csv(solutions: Sequence[Found], *, theta_dot: Mapping[str, FloatArray] | None = None) -> str:
    """t and θ(t) of every solution, one row per sample: ``label,class,mu_f,t,theta1,theta2,theta3``."""
    lines = ["label,homotopy_class,mu_f,t,theta1,theta2,theta3"]
    for f in solutions:
        klass = "" if f.homotopy_class is None else str(f.homotopy_class)
        for t, th in zip(f.t, f.theta, strict=True):
            lines.append(f"{f.label},{klass},{f.mu:.12g},{t:.6g}," + ",".join(f"{v:.12g}" for v in th))
    return "\n".join(lines) + "\n"


def sweep_csv(
    mu: FloatArray, E: FloatArray, r: FloatArray, failed: Sequence[str | None], mismatch: FloatArray, sv: FloatArray
) -> str:
    """The sweep, one row per sample: ``mu,E,r,velocity_mismatch,min_singular_value,failure``."""
    lines = ["mu,E,r,velocity_mismatch,min_singular_value,failure"]
    for i in range(len(mu)):
        vals = [mu[i], E[i], r[i], mismatch[i], sv[i]]
        cells = ["" if not math.isfinite(float(v)) else f"{float(v):.12g}" for v in vals]
        reason = failed[i] or ""
        cells.append(f'"{reason}"' if "," in reason else reason)
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"
