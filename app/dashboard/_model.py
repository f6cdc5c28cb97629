"""What a session asks for (inputs) and what it has found (solutions), with its JSON form.

Inputs are small frozen dataclasses: a GUI callback builds a new one and submits it,
the worker computes from it. :func:`session_to_json` / :func:`session_from_json`
save and load a session; loading validates everything and never trusts numbers it
could recompute (solutions are re-solved from their μ_f). Every size is bounded and
the bound is said: the file's bytes, its nesting depth, the characters of each
number, and every field's range (:data:`BOUNDS`, shared with the controls and the
engine, so a value refused here is refused when typed, too).
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from redundancy_lab.core import COSTS, METHODS, PAPER, POTENTIALS, PeriodicSolution, RedundancyError, SearchResult

from .._limits import DASHBOARD

FloatArray = NDArray[np.float64]

StartMode = Literal["theta1", "fiber", "theta0"]
LINK_COUNTS = tuple(range(int(DASHBOARD["links"].low), int(DASHBOARD["links"].high) + 1))
"""Numbers of links the dashboard offers (the length of ``Inputs.lengths``)."""
FOUR_LINK_THETA2 = -0.8
"""Default θ₂ of a 4-link start (with θ₁ = π/4: the README's 4-link catalog example)."""
SESSION_FORMAT = "redundancy-lab-session"
"""The ``format`` field of a session file."""
SESSION_VERSION = 3
"""The ``version`` field of a session file this code writes (version 2: each solution carries its task;
version 3: the task may be any closed path, ``inputs.task``, ``time_law``, ``clockwise``, ``task_fit``)."""
READ_VERSIONS = (1, 2, 3)
"""Session versions this code reads (version 1 files have no task per solution: those are searched for)."""
MAX_SESSION_BYTES = 1_000_000
"""Largest session file accepted for loading."""
MAX_DEPTH = 16
"""Deepest nesting of arrays and objects accepted in a session file (the format needs 6)."""
MAX_NUMBER_CHARS = 32
"""Most characters of one number in a session file (a double needs at most 24)."""
MAX_LABEL_CHARS = 32
"""Most characters of a solution label."""
BOUNDS: dict[str, tuple[float, float]] = {name: (limit.low, limit.high) for name, limit in DASHBOARD.items()}
"""Closed range of each input (from :data:`app._limits.DASHBOARD`), the same for the controls, the engine and the loader."""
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
    theta2: float = FOUR_LINK_THETA2
    """θ₂ [rad] of a 4-link arm's start (with θ₁; θ₃, θ₄ by inverse kinematics); unused for 3 links."""


@dataclasses.dataclass(frozen=True)
class Inputs:
    """Everything that defines the problem and its sweep."""

    radius: float = 1.0
    """Circle radius R."""
    center: float = 6.0
    """Circle centre (C, 0)."""
    lengths: tuple[float, ...] = PAPER.lengths
    """Link lengths l₁, l₂, l₃ (and l₄ for a 4-link arm: the number of links is their count)."""
    masses: tuple[float, ...] = PAPER.masses
    """Point masses at the distal link ends (one per link)."""
    cost: str = "velocity"
    """``velocity`` (½‖θ̇‖²) or ``kinetic`` (½θ̇ᵀMθ̇)."""
    start: Start = Start()
    """How θ(t₀) is chosen."""
    samples: int = 1001
    """Samples of the E(μ), r(μ) sweep."""
    potential: str = "none"
    """The potential g of the cost's ρ g term: ``none``, ``manipulability`` or ``obstacles`` (eq. 6)."""
    rho: float = 0.0
    """ρ, the weight of the potential term (ignored with potential ``none``)."""
    obstacles: tuple[tuple[float, float, float], ...] = ()
    """Discs (x, y, radius) in the scene; they enter the cost only with potential ``obstacles``."""
    task: str = ""
    """The task as ``--task`` SPEC (``circle:…``, ``ellipse:…``, ``figure8:…``, ``lissajous:…``, ``csv:NAME``);
    ``""``: the circle about (C, 0) of ``radius`` and ``center`` (the paper's Task 1). See :mod:`._task_choice`."""
    time_law: str = "constant"
    """``constant`` or ``rest-to-rest`` (the CLI's ``--time-law``)."""
    clockwise: bool = False
    """Trace the task clockwise (the CLI's ``--clockwise``)."""
    task_fit: tuple[float, ...] = ()
    """A csv task's fit: (rows, residual, c_x, c_y, then a_kx, a_ky, b_kx, b_ky for k = 1..K), counter-clockwise."""


@dataclasses.dataclass(frozen=True)
class SearchParams:
    """The inputs of one search for μ_f."""

    mu0: float = 0.0
    """Initial μ₀ (its first component for n ≥ 4 links)."""
    mu0_rest: tuple[float, ...] = ()
    """The further components of μ₀ (μ₀,₂ for 4 links; empty for 3 links)."""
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
    solution: PeriodicSolution
    """μ_f (shape (n−2,)), θ(t₀), E, r, the velocity mismatch, σ_min and the homotopy class (its ``value`` None with
    the ``reason`` where it cannot be computed)."""
    result: SearchResult
    """The search that found (or re-found) it: its status, message and history."""
    t: FloatArray
    """Sample times over one period, shape (T,)."""
    theta: FloatArray
    """θ(t), shape (T, n)."""
    origin: str
    """How it was found, e.g. ``search from μ₀ = 0``."""
    theta_dot: FloatArray | None = None
    """θ̇(t), shape (T, n), from the same integration as ``theta`` (``None``: not kept)."""


class SessionFileError(ValueError):
    """A session file that cannot be loaded; the message says why."""


def _finite(value: Any, name: str, *, lo: float | None = None, hi: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SessionFileError(f"{name} must be a number, got {type(value).__name__}")
    try:
        v = float(value)
    except OverflowError:
        raise SessionFileError(f"{name} must be finite, got an integer of {len(str(value))} digits") from None
    if not math.isfinite(v):
        raise SessionFileError(f"{name} must be finite, got {value!r}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise SessionFileError(f"{name} = {v:g} is outside [{lo:g}, {hi:g}]")
    return v


def _triple(value: Any, name: str, *, lo: float, hi: float, sizes: tuple[int, ...] = (3,)) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) not in sizes:
        raise SessionFileError(f"{name} must be a list of {' or '.join(map(str, sizes))} numbers")
    out = tuple(_finite(v, f"{name}[{i}]", lo=lo, hi=hi) for i, v in enumerate(value))
    return out  # type: ignore[return-value]


def _disc(value: Any, name: str) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise SessionFileError(f"{name} must be a disc [x, y, radius]")
    (xlo, xhi), (rlo, rhi) = BOUNDS["obstacle_xy"], BOUNDS["obstacle_radius"]
    x = _finite(value[0], f"{name}[0] (x)", lo=xlo, hi=xhi)
    y = _finite(value[1], f"{name}[1] (y)", lo=xlo, hi=xhi)
    return x, y, _finite(value[2], f"{name}[2] (radius)", lo=rlo, hi=rhi)


def _integer(value: Any, name: str, key: str) -> int:
    lo, hi = BOUNDS[key]
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        shown = f"an integer of {len(str(value))} digits" if isinstance(value, int) and abs(value) > 10**12 else repr(value)
        raise SessionFileError(f"{name} must be an integer in [{lo:,.0f}, {hi:,.0f}], got {shown}")
    return value


def _choice(value: Any, name: str, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise SessionFileError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return str(value)


def inputs_to_dict(inputs: Inputs) -> dict[str, Any]:
    """Plain-JSON form of :class:`Inputs`."""
    d = dataclasses.asdict(inputs)
    d["lengths"] = list(inputs.lengths)
    d["masses"] = list(inputs.masses)
    d["start"]["theta0"] = None if inputs.start.theta0 is None else list(inputs.start.theta0)
    d["obstacles"] = [list(disc) for disc in inputs.obstacles]
    d["task_fit"] = list(inputs.task_fit)
    return d


def check_inputs(inputs: Inputs) -> None:
    """Refuse inputs outside :data:`BOUNDS` (typed into a box, or built in code).

    Raises:
        RedundancyError: Naming the input, its value and its range.
    """
    checks = [
        ("R", inputs.radius, "radius"),
        ("C", inputs.center, "center"),
        *((f"l{i + 1}", v, "lengths") for i, v in enumerate(inputs.lengths)),
        *((f"m{i + 1}", v, "masses") for i, v in enumerate(inputs.masses)),
        ("sweep samples", inputs.samples, "samples"),
    ]
    for name, value, key in checks:
        lo, hi = BOUNDS[key]
        if not (lo <= value <= hi and math.isfinite(value)):  # compare first: a huge int overflows isfinite
            raise RedundancyError(f"{name} = {shown_number(value)} is outside [{lo:g}, {hi:g}] (the range of its control)")
    if int(inputs.samples) != inputs.samples:
        raise RedundancyError(f"sweep samples must be a whole number, got {shown_number(inputs.samples)}")
    if len(inputs.lengths) not in LINK_COUNTS or len(inputs.masses) != len(inputs.lengths):
        raise RedundancyError(
            f"the dashboard's arm has 3 or 4 links with one mass each, got {len(inputs.lengths)} lengths "
            f"and {len(inputs.masses)} masses"
        )
    check_potential(inputs)


def check_potential(inputs: Inputs) -> None:
    """Refuse a potential, ρ or discs outside :data:`BOUNDS` (at most 32 discs, each finite and in range).

    Raises:
        RedundancyError: Naming the disc, the value and its range.
    """
    if inputs.potential not in POTENTIALS:
        raise RedundancyError(f"potential must be one of {', '.join(POTENTIALS)}, got {inputs.potential!r}")
    lo, hi = BOUNDS["rho"]
    if not (lo <= inputs.rho <= hi and math.isfinite(inputs.rho)):
        raise RedundancyError(f"ρ = {shown_number(inputs.rho)} is outside [{lo:g}, {hi:g}] (the range of its slider)")
    most = int(BOUNDS["obstacles"][1])
    if len(inputs.obstacles) > most:
        raise RedundancyError(f"{len(inputs.obstacles)} discs: at most {most} obstacles are allowed")
    for i, disc in enumerate(inputs.obstacles, start=1):
        if len(disc) != 3:
            raise RedundancyError(f"disc {i} must be (x, y, radius), got {len(disc)} numbers")
        named = (("x", disc[0], "obstacle_xy"), ("y", disc[1], "obstacle_xy"), ("radius", disc[2], "obstacle_radius"))
        for name, value, key in named:
            lo, hi = BOUNDS[key]
            if not (lo <= value <= hi and math.isfinite(value)):
                raise RedundancyError(f"disc {i}: {name} = {shown_number(value)} is outside [{lo:g}, {hi:g}]")


def shown_number(value: float) -> str:
    """A number for a message: integers with thousands separators (or their digit count), floats to 6 digits."""
    if isinstance(value, int) and not isinstance(value, bool):
        return f"{value:,}" if abs(value) < 10**15 else f"an integer of {len(str(abs(value)))} digits"
    return f"{value:.6g}"


def check_search(params: SearchParams) -> None:
    """Refuse search settings outside :data:`BOUNDS` and (0, 1).

    Raises:
        RedundancyError: Naming the setting, its value and its range.
    """
    lo, hi = BOUNDS["max_iter"]
    if not lo <= params.max_iter <= hi:
        raise RedundancyError(f"max iterations = {shown_number(params.max_iter)} is outside [{lo:,.0f}, {hi:,.0f}]")
    lo, hi = BOUNDS["mu0"]
    if not (lo <= params.mu0 <= hi and math.isfinite(params.mu0)):
        raise RedundancyError(f"μ₀ = {params.mu0:.6g} is outside [{lo:g}, {hi:g}]")
    for i, v in enumerate(params.mu0_rest, start=2):
        if not (lo <= v <= hi and math.isfinite(v)):
            raise RedundancyError(f"μ₀,{i} = {v:.6g} is outside [{lo:g}, {hi:g}]")
    if not (math.isfinite(params.sigma) and 0.0 < params.sigma < 1.0):
        raise RedundancyError(f"σ = {params.sigma:.6g} must lie in (0, 1)")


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
        theta0=None if theta0 is None else _triple(theta0, "inputs.start.theta0", lo=-100, hi=100),
        theta2=_finite(start_d.get("theta2", FOUR_LINK_THETA2), "inputs.start.theta2", lo=-100, hi=100),
    )
    if mode == "theta0" and start.theta0 is None:
        raise SessionFileError("inputs.start.theta0 is needed in mode 'theta0'")
    samples = _integer(d.get("samples", 1001), "inputs.samples", "samples")
    lo, hi = BOUNDS["lengths"]
    lengths = _triple(d.get("lengths", list(PAPER.lengths)), "inputs.lengths", lo=lo, hi=hi, sizes=LINK_COUNTS)
    lo, hi = BOUNDS["masses"]
    masses = _triple(d.get("masses", [1.0] * len(lengths)), "inputs.masses", lo=lo, hi=hi, sizes=(len(lengths),))
    discs = d.get("obstacles", [])
    if not isinstance(discs, list):
        raise SessionFileError("inputs.obstacles must be a list of discs [x, y, radius]")
    most = int(BOUNDS["obstacles"][1])
    if len(discs) > most:
        raise SessionFileError(f"inputs.obstacles has {len(discs)} discs; at most {most} are allowed")
    obstacles = tuple(_disc(disc, f"inputs.obstacles[{i}]") for i, disc in enumerate(discs))
    task = _task_fields(d)
    return Inputs(
        radius=_finite(d.get("radius"), "inputs.radius", lo=BOUNDS["radius"][0], hi=BOUNDS["radius"][1]),
        center=_finite(d.get("center"), "inputs.center", lo=BOUNDS["center"][0], hi=BOUNDS["center"][1]),
        lengths=lengths,
        masses=masses,
        cost=_choice(d.get("cost", "velocity"), "inputs.cost", COSTS),
        start=start,
        samples=samples,
        potential=_choice(d.get("potential", "none"), "inputs.potential", POTENTIALS),
        rho=_finite(d.get("rho", 0.0), "inputs.rho", lo=BOUNDS["rho"][0], hi=BOUNDS["rho"][1]),
        obstacles=obstacles,  # type: ignore[arg-type]
        **task,
    )


def _task_fields(d: Mapping[str, Any]) -> dict[str, Any]:
    """``task``, ``time_law``, ``clockwise`` and ``task_fit`` of the inputs (absent before version 3: Task 1's circle)."""
    from redundancy_lab.core import TIME_LAWS

    from ._task_choice import MAX_SPEC_CHARS, task_of

    spec = d.get("task", "")
    if not isinstance(spec, str) or len(spec) > MAX_SPEC_CHARS or not spec.isprintable():
        raise SessionFileError(f"inputs.task must be a task spec of at most {MAX_SPEC_CHARS} printable characters")
    clockwise = d.get("clockwise", False)
    if not isinstance(clockwise, bool):
        raise SessionFileError(f"inputs.clockwise must be true or false, got {clockwise!r}")
    fit = d.get("task_fit", [])
    if not isinstance(fit, list) or len(fit) > 4 + 4 * 64:
        raise SessionFileError("inputs.task_fit must be a list of at most 260 numbers")
    fields = {
        "task": spec,
        "time_law": _choice(d.get("time_law", "constant"), "inputs.time_law", TIME_LAWS),
        "clockwise": clockwise,
        "task_fit": tuple(_finite(v, f"inputs.task_fit[{i}]", lo=-1e6, hi=1e6) for i, v in enumerate(fit)),
    }
    try:
        task_of(Inputs(**fields))  # type: ignore[arg-type]
    except RedundancyError as exc:
        raise SessionFileError(f"inputs.task: {exc}") from None
    return fields


def search_from_dict(d: Any) -> SearchParams:
    """Validated :class:`SearchParams` from its JSON form."""
    if not isinstance(d, Mapping):
        raise SessionFileError("search must be an object")
    max_iter = _integer(d.get("max_iter", 200), "search.max_iter", "max_iter")
    sigma = _finite(d.get("sigma", 0.5), "search.sigma", lo=0.0, hi=1.0)
    if not 0.0 < sigma < 1.0:
        raise SessionFileError(f"search.sigma must lie in (0, 1), got {sigma:g}")
    tol = _finite(d.get("tol", 1e-8), "search.tol", lo=1e-15, hi=10.0)
    mu0 = d.get("mu0", 0.0)
    if isinstance(mu0, list):  # μ₀ as an array of shape (n − 2,); a number (old files, 3 links) is its first component
        if not 1 <= len(mu0) <= max(LINK_COUNTS) - 2:
            raise SessionFileError(f"search.mu0 must be a number or a list of 1 to {max(LINK_COUNTS) - 2} numbers")
        parts = [_finite(v, f"search.mu0[{i}]", lo=BOUNDS["mu0"][0], hi=BOUNDS["mu0"][1]) for i, v in enumerate(mu0)]
    else:
        parts = [_finite(mu0, "search.mu0", lo=BOUNDS["mu0"][0], hi=BOUNDS["mu0"][1])]
    return SearchParams(
        mu0=parts[0],
        mu0_rest=tuple(parts[1:]),
        sigma=sigma,
        method=_choice(d.get("method", "paper"), "search.method", METHODS),
        tol=tol,
        max_iter=max_iter,
    )


def search_to_dict(search: SearchParams) -> dict[str, Any]:
    """Plain-JSON form of :class:`SearchParams`: μ₀ a number for 3 links (as before), an array of shape (n − 2,) else."""
    d = dataclasses.asdict(search)
    rest = d.pop("mu0_rest")
    if rest:
        d["mu0"] = [search.mu0, *rest]
    return d


def result_record(result: SearchResult) -> dict[str, Any]:
    """A search result as plain JSON (the ``solve --json`` keys that make sense here)."""
    shot = result.shot
    return {
        "mu_f": [float(v) for v in result.mu_f],
        "E": _num(shot.solution.E),
        "r": _num(shot.solution.r),
        "iterations": result.iterations,
        "status": result.status,
        "message": result.message,
        "shots": result.shots,
        "velocity_mismatch": _num(shot.solution.velocity_mismatch),
        "min_singular_value": _num(shot.solution.min_singular_value),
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
    task: Inputs | None = None,
) -> str:
    """The session file: inputs, search settings, solutions with classes and histories.

    Each solution carries the task it was solved at (``task``: arm, cost, circle and
    start; by default ``inputs``, where the dashboard's solutions always are) and that
    task's θ(t₀), so loading re-solves it there and tracks it to the session's task.
    """
    own = inputs_to_dict(inputs if task is None else task)
    own_theta0 = None if theta0 is None else [float(v) for v in theta0]
    doc: dict[str, Any] = {
        "format": SESSION_FORMAT,
        "version": SESSION_VERSION,
        "inputs": inputs_to_dict(inputs),
        "search": search_to_dict(search),
        "theta0": None if theta0 is None else [float(v) for v in theta0],
        "manipulability": manipulability,
        "selected": selected,
        "last_search": None if last_search is None else result_record(last_search),
        "solutions": [
            {
                "label": f.label,
                "origin": f.origin,
                "homotopy_class": f.solution.homotopy_class.value,
                "class_reason": f.solution.homotopy_class.reason,
                "task": own,
                "task_theta0": own_theta0,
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
    solutions: tuple[tuple[str, float | tuple[float, ...]], ...]
    """(label, μ_f) of each saved solution, to be re-solved from μ_f (a number for 3 links, n − 2 numbers else)."""
    selected: str | None
    """Label of the selected solution."""
    tasks: tuple[Inputs | None, ...] = ()
    """The task each solution was solved at (``None``: unknown, a version 1 file), parallel to ``solutions``."""


def session_from_json(data: bytes | str) -> LoadedSession:
    """Validate a session file (size, JSON, format, version, every field) and read it.

    Raises:
        SessionFileError: With a message that says what is wrong.
    """
    try:
        raw = data.encode() if isinstance(data, str) else bytes(data)
    except UnicodeEncodeError:
        raise SessionFileError("the file is not UTF-8 text") from None
    if len(raw) > MAX_SESSION_BYTES:
        raise SessionFileError(f"the file has {len(raw):,} bytes; a session file may have at most {MAX_SESSION_BYTES:,}")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SessionFileError("the file is not UTF-8 text") from None
    depth = nesting_depth(text)
    if depth > MAX_DEPTH:
        raise SessionFileError(f"the file nests arrays and objects {depth:,} deep; a session file may nest at most {MAX_DEPTH}")
    try:
        doc = json.loads(text, parse_int=_parse_int, parse_float=_parse_float, parse_constant=_parse_constant)
    except json.JSONDecodeError as exc:
        raise SessionFileError(f"the file is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None
    except RecursionError:  # not reached after the depth check; kept so no input can end in a traceback
        raise SessionFileError(f"the file nests too deeply; a session file may nest at most {MAX_DEPTH}") from None
    if not isinstance(doc, dict) or doc.get("format") != SESSION_FORMAT:
        raise SessionFileError(f"not a redundancy-lab session file (its 'format' must be {SESSION_FORMAT!r})")
    version = doc.get("version")
    if isinstance(version, bool) or version not in READ_VERSIONS:
        raise SessionFileError(
            f"unsupported session version {version!r} (this dashboard reads versions {', '.join(map(str, READ_VERSIONS))})"
        )
    inputs = inputs_from_dict(doc.get("inputs"))
    search = search_from_dict(doc.get("search", {}))
    sols = doc.get("solutions", [])
    if not isinstance(sols, list):
        raise SessionFileError("solutions must be a list")
    if len(sols) > MAX_SOLUTIONS:
        raise SessionFileError(f"the file has {len(sols)} solutions; at most {MAX_SOLUTIONS} are kept")
    out: list[tuple[str, float | tuple[float, ...]]] = []
    tasks: list[Inputs | None] = []
    n_mu = len(inputs.lengths) - 2
    for i, s in enumerate(sols):
        if not isinstance(s, Mapping):
            raise SessionFileError(f"solutions[{i}] must be an object")
        label = s.get("label")
        if not isinstance(label, str) or not 0 < len(label) <= MAX_LABEL_CHARS or not label.isprintable():
            raise SessionFileError(f"solutions[{i}].label must be printable text of 1 to {MAX_LABEL_CHARS} characters")
        mu = s.get("mu_f")
        if n_mu > 1:
            if not isinstance(mu, list) or len(mu) != n_mu:
                raise SessionFileError(f"solutions[{i}].mu_f must be a list of {n_mu} numbers ({n_mu + 2} links)")
            out.append((label, tuple(_finite(v, f"solutions[{i}].mu_f[{j}]", lo=-1e6, hi=1e6) for j, v in enumerate(mu))))
        else:
            if not isinstance(mu, list) or len(mu) != 1:
                raise SessionFileError(f"solutions[{i}].mu_f must be a list of one number (3 links)")
            out.append((label, _finite(mu[0], f"solutions[{i}].mu_f[0]", lo=-1e6, hi=1e6)))
        own = s.get("task") if version >= 2 else None
        try:
            tasks.append(None if own is None else inputs_from_dict(own))
        except SessionFileError as exc:
            raise SessionFileError(f"solutions[{i}].task: {exc}") from None
    selected = doc.get("selected")
    if selected is not None and not (isinstance(selected, str) and len(selected) <= MAX_LABEL_CHARS and selected.isprintable()):
        raise SessionFileError("selected must be a label or null")
    return LoadedSession(inputs=inputs, search=search, solutions=tuple(out), selected=selected, tasks=tuple(tasks))


_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')
"""A JSON string literal (so brackets inside strings are not counted)."""


def nesting_depth(text: str) -> int:
    """Deepest nesting of ``[`` and ``{`` in JSON text (brackets inside strings do not count)."""
    bare = _STRING.sub("", text)
    if not bare:
        return 0
    codes = np.frombuffer(bare.encode("utf-8", "replace"), dtype=np.uint8)
    steps = np.isin(codes, (ord("["), ord("{"))).astype(np.int64) - np.isin(codes, (ord("]"), ord("}")))
    return int(np.cumsum(steps).max(initial=0))


def _parse_int(s: str) -> int:
    if len(s) > MAX_NUMBER_CHARS:
        raise SessionFileError(f"a number in the file has {len(s):,} characters; at most {MAX_NUMBER_CHARS} are read")
    return int(s)


def _parse_float(s: str) -> float:
    if len(s) > MAX_NUMBER_CHARS:
        raise SessionFileError(f"a number in the file has {len(s):,} characters; at most {MAX_NUMBER_CHARS} are read")
    return float(s)


def _parse_constant(s: str) -> float:
    raise SessionFileError(f"the file holds {s}, which is not a finite number (nor standard JSON)")
