"""What a tab exports: the session file, CSVs of trajectories and sweep, figures as HTML.

Each function builds the bytes of one download from a :class:`State` (or the
figures a tab last drew); :class:`NothingToExport` says why there is nothing yet.
CSV text fields are always quoted, and a text field that a spreadsheet would read
as a formula (leading ``=``, ``+``, ``-``, ``@``, tab or carriage return) is prefixed
with a single quote.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import plotly.graph_objects as go
from numpy.typing import NDArray

from .. import figures
from . import _four_link as four_link
from ._engine import State
from ._model import Found, session_to_json

FloatArray = NDArray[np.float64]

SESSION_FILE = "redundancy-lab-session.json"
"""File name of the session download."""
TRAJECTORIES_FILE = "trajectories.csv"
"""File name of the trajectories download."""
SWEEP_FILE = "sweep.csv"
"""File name of the sweep download."""
FIGURE_FILES = {
    "E(μ) and r(μ)": "sweep",
    "phase portrait": "phase",
    "winding count": "winding",
    "search history": "history",
    "lifting": "lifting",
    "local vs global": "local",
    "joint trajectories": "joint_trajectories",
    "motion (Fig. 7)": "stroboscope",
    "workspace": "workspace",
}
"""Figure name (as offered in the Export folder) → its part, also the HTML file's stem."""
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
"""Leading characters that make a spreadsheet read a cell as a formula."""


class NothingToExport(ValueError):
    """There is nothing to download yet; the message says why."""


def csv_text(value: object) -> str:
    """A CSV text cell: quoted, inner quotes doubled, a formula-like start neutralised with ``'``."""
    text = str(value)
    if text.startswith(FORMULA_STARTS):
        text = "'" + text
    return '"' + text.replace('"', '""') + '"'


def _csv_row(cells: Iterable[str]) -> str:
    return ",".join(cells)


def _number(v: float, fmt: str = ".12g") -> str:
    return "" if not math.isfinite(float(v)) else format(float(v), fmt)


def trajectories_csv(solutions: Sequence[Found]) -> str:
    """t and θ(t) of every solution, one row per sample: ``label,homotopy_class,mu_f,t,theta1,theta2,theta3``."""
    n = max((f.theta.shape[1] for f in solutions), default=3)  # 4 links: mu_f2 and theta4 too
    mus = ("mu_f", *(f"mu_f{k}" for k in range(2, n - 1)))
    header = ("label", "homotopy_class", *mus, "t", *(f"theta{k}" for k in range(1, n + 1)))
    lines = [_csv_row(csv_text(h) for h in header)]
    for f in solutions:
        label = csv_text(f.label)
        value = f.solution.homotopy_class.value
        klass = "" if value is None else str(int(value))
        mu = [_number(v) for v in f.solution.mu] if n > 3 else [_number(f.solution.mu[0])]
        for t, th in zip(f.t, f.theta, strict=True):
            lines.append(_csv_row((label, klass, *mu, _number(t, ".6g"), *(_number(v) for v in th))))
    return "\n".join(lines) + "\n"


def sweep_csv(
    mu: FloatArray, E: FloatArray, r: FloatArray, failed: Sequence[str | None], mismatch: FloatArray, sv: FloatArray
) -> str:
    """The sweep, one row per sample: ``mu,E,r,velocity_mismatch,min_singular_value,failure``."""
    header = ("mu", "E", "r", "velocity_mismatch", "min_singular_value", "failure")
    lines = [_csv_row(csv_text(h) for h in header)]
    for i in range(len(mu)):
        cells = [_number(v) for v in (mu[i], E[i], r[i], mismatch[i], sv[i])]
        cells.append(csv_text(failed[i] or ""))
        lines.append(_csv_row(cells))
    return "\n".join(lines) + "\n"


def session_bytes(state: State) -> bytes:
    """The session file of a state (inputs, search settings, solutions, error and notes)."""
    return session_to_json(
        state.inputs,
        state.search_params,
        state.solutions,
        theta0=None if state.problem is None else state.problem.theta0,
        manipulability=None if state.problem is None else state.problem.manipulability,
        last_search=state.last_search,
        selected=state.selected,
        extra={"error": state.error, "notes": list(state.notes)},
    ).encode()


def trajectories_bytes(state: State) -> bytes:
    """The trajectories CSV of a state's solutions."""
    return trajectories_csv(state.solutions).encode()


def sweep_bytes(state: State) -> bytes:
    """The sweep CSV of a state (:class:`NothingToExport` without a sweep)."""
    if state.plane is not None:  # 4 links: the μ-plane grid
        return four_link.plane_csv(state.plane).encode()
    sw = state.sweep
    if sw is None:
        raise NothingToExport("there is no sweep to export (invalid input or still computing)")
    s = sw.shots
    return sweep_csv(sw.mu, s.E, s.r, s.failed, s.velocity_mismatch, s.min_singular_value).encode()


def figure_filename(name: str) -> str:
    """The HTML file name of a figure offered in the Export folder."""
    return FIGURE_FILES[name] + ".html"


def figure_bytes(drawn: Mapping[str, go.Figure], name: str) -> bytes:
    """A drawn figure as a stand-alone HTML page (:class:`NothingToExport` if not drawn yet)."""
    fig = drawn.get(FIGURE_FILES[name])
    if fig is None:
        raise NothingToExport("that figure has not been drawn yet")
    return figures.to_html(fig).encode()
