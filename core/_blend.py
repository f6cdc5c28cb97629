"""Blending one closed task into another, and a task rebuilt from its Fourier series.

Tracking a periodic solution (:func:`core._track.track`) follows it while one number
moves. Between two tasks of different families (a circle and an ellipse, a figure-eight
and a path read from a file) that number is the blend weight w ∈ [0, 1] of

    x_w(u) = (1 − w) x_a(u) + w x_b(u),

the offset and every Fourier coefficient blended, the shorter series padded with zero
harmonics: w = 0 is task a, w = 1 task b, and x_w is smooth in w, so the branch μ_f(w)
of a solution can be followed from a to b. Both tasks must share the time law
(x_w(t) = x_w(s(t)) needs one s).

:func:`series_task` rebuilds a ``csv`` task from the counter-clockwise series of its fit
(a dashboard session keeps the series, not the file).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ._errors import require
from ._task import HARMONICS_MAX, TIME_LAWS, Task

BLEND = "blend"
"""The family (and the tracked parameter's name) of a blended task."""


def _padded(task: Task, harmonics: int) -> np.ndarray:
    coef = np.zeros(4 * harmonics)
    coef[: len(task.coefficients)] = task.coefficients
    return coef


def blend_tasks(a: Task, b: Task, w: float) -> Task:
    """The task x_w = (1 − w) x_a + w x_b (module docstring); ``a`` at w = 0 and ``b`` at w = 1 exactly.

    Args:
        a: The task at w = 0.
        b: The task at w = 1 (the same time law as ``a``).
        w: The blend weight (finite; values a little outside [0, 1] are allowed for finite differences).

    Raises:
        RedundancyError: Different time laws or a non-finite weight.
    """
    require(math.isfinite(w), f"the blend weight must be finite, got {w!r}")
    require(
        a.time_law == b.time_law,
        f"tasks of different time laws ({a.time_law}, {b.time_law}) cannot be blended: x_w(t) needs one law s(t)",
    )
    if w == 0.0:
        return a
    if w == 1.0:
        return b
    k = max(a.harmonics, b.harmonics)
    coef = (1.0 - w) * _padded(a, k) + w * _padded(b, k)
    offset = tuple((1.0 - w) * np.asarray(a.offset) + w * np.asarray(b.offset))
    return Task(
        family=BLEND,
        parameters=(("W", float(w)),),
        offset=(float(offset[0]), float(offset[1])),
        coefficients=tuple(float(v) + 0.0 for v in coef),
        time_law=a.time_law,
        clockwise=b.clockwise,
    )


def series_task(
    offset: Sequence[float],
    coefficients: Sequence[float],
    *,
    name: str,
    rows: int,
    residual: float,
    time_law: str = "constant",
    clockwise: bool = False,
) -> Task:
    """A ``csv`` task from the counter-clockwise Fourier series of its fit (as :meth:`Task.from_csv` made it).

    Args:
        offset: c = (c_x, c_y).
        coefficients: (a_kx, a_ky, b_kx, b_ky) for k = 1..K, flattened, of the file's own sense.
        name: The file's name (reported as the task's source).
        rows: Rows the file had.
        residual: Largest distance of the fit from the rows.
        time_law: ``constant`` or ``rest-to-rest``.
        clockwise: Reverse the sense (x(u) → x(−u)).

    Raises:
        RedundancyError: A series of the wrong length or with non-finite numbers.
    """
    coef = [float(v) for v in coefficients]
    c = [float(v) for v in offset]
    require(len(c) == 2, f"csv task {name}: the offset must be 2 numbers, got {len(c)}")
    require(
        len(coef) % 4 == 0 and 1 <= len(coef) // 4 <= HARMONICS_MAX,
        f"csv task {name}: the series must have 4 numbers per harmonic for 1 to {HARMONICS_MAX} harmonics, got {len(coef)}",
    )
    require(all(math.isfinite(v) for v in (*c, *coef, residual)), f"csv task {name}: every number must be finite")
    require(time_law in TIME_LAWS, f"the time law must be one of {', '.join(TIME_LAWS)}, got {time_law!r}")
    harmonics = [tuple(coef[i : i + 4]) for i in range(0, len(coef), 4)]
    params = {"rows": float(rows), "harmonics": float(len(harmonics)), "residual": float(residual)}
    return Task._make(
        "csv", params, (c[0], c[1]), harmonics, time_law=time_law, clockwise=clockwise,  # type: ignore[arg-type]
        source=name, fit_residual=float(residual),
    )  # fmt: skip
