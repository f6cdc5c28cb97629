"""E(μ) for a session before the solver is compiled (the numpy preview of core).

While the warm-up compiles the kernel on a cold cache, :func:`preview_fields` builds the
problem (kinematics only) and sweeps it with :func:`~redundancy_lab.core.preview_sweep`,
so the first E(μ) plot and the phase portrait's fibers are in the page within seconds.
The figure and the status line say it is a preview; once the solver is ready the engine
sweeps again with the kernel and searches and follows the solutions as usual.
"""

from __future__ import annotations

from typing import Any

from redundancy_lab.core import RedundancyError, preview_sweep, previewable

from ._model import Inputs

PREVIEW_NOTE = "E(μ) shown is a quick numpy preview; the solutions follow once the solver is compiled"
"""Added to the status line while the preview is shown."""


def preview_fields(inputs: Inputs) -> dict[str, Any] | None:
    """The ``State`` fields of the preview of ``inputs``; ``None`` if there is none (bad input, other cost).

    Bad input is left to the engine's normal path, which reports it once the solver is ready.
    """
    from ._engine import build_problem, fiber_set  # (the engine imports this module)

    try:
        problem, notes, s = build_problem(inputs)
        if not previewable(problem):
            return None
        result = preview_sweep(problem, samples=inputs.samples)
    except RedundancyError:
        return None
    if not bool(result.shots.ok.any()):
        return None
    fibers, fiber_notes = fiber_set(problem)
    return {
        "inputs": inputs,
        "problem": problem,
        "shown": problem,
        "error": None,
        "notes": notes + fiber_notes,
        "fiber_s": s,
        "sweep": result,
        "fibers": fibers,
        "solutions": (),
        "last_search": None,
        "last_search_label": None,
        "catalog": None,
        "local": None,
    }
