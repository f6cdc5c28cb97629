"""The JSON record of one periodic solution: the keys every command writes for one.

``catalog``, ``continue``, ``lift``, ``track`` and ``optimize-start`` write a solution's
μ, E, r, velocity mismatch, σ_min and class the same way (keys are only ever added).
"""

from __future__ import annotations

from typing import Any

from redundancy_lab.core import PeriodicSolution


def solution_record(solution: PeriodicSolution, *, mu_as_list: bool = False) -> dict[str, Any]:
    """The keys of one :class:`~redundancy_lab.core.PeriodicSolution`.

    Args:
        solution: The solution.
        mu_as_list: Write ``mu_f`` as a list (n ≥ 4, or a command that always did); else the
            number μ_f of a 3-link arm.
    """
    klass = solution.homotopy_class
    return {
        "mu_f": solution.mu.tolist() if mu_as_list else float(solution.mu[0]),
        "theta0": solution.theta0.tolist(),
        "E": solution.E,
        "r": solution.r,
        "velocity_mismatch": solution.velocity_mismatch,
        "min_singular_value": solution.min_singular_value,
        "homotopy_class": None if klass is None else klass.value,
        "class_reason": None if klass is None else klass.reason,
        "winding": None if klass is None else klass.winding,
    }
