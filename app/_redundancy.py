"""CLI output for redundancy above one: the box catalog (n ≥ 4) and `solve`'s cheaper-known check."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from redundancy_lab.core import CatalogND, Problem, RedundancyError, SearchResult, catalog, cost_unit

from ._arguments import with_task
from ._output import dump_json, table
from ._records import solution_record

SAME_ROOT = 1e-6
"""A catalogued μ within SAME_ROOT·(1 + ‖μ‖∞) of the search's μ_f is the solution the search found."""


def catalog_nd_record(problem: Problem, result: CatalogND) -> dict[str, Any]:
    """The ``catalog --json`` object for n ≥ 4 (the n = 3 keys that apply, plus the box search's own)."""
    return {
        "solutions": [
            {
                **solution_record(s.solution, mu_as_list=True),
                "paper_attracting": s.paper_attracting,
                "isolation": s.isolation,
                "seeds": s.seeds,
            }
            for s in result.solutions
        ],
        "traps": None,
        "gaps": None,
        "elapsed_s": result.elapsed_s,
        "mu_range": list(result.mu_range),
        "box": result.box.tolist(),
        "samples": result.samples,
        "spacing": result.spacing.tolist(),
        "seeds": result.seeds,
        "grid_failed": result.grid_failed,
        "promising": result.promising,
        "cell_seeds": result.cell_seeds,
        "outcomes": dataclasses.asdict(result.outcomes),
        "missed": result.missed,
        "shots": result.shots,
        "class_reason": result.class_reason,
        "warnings": list(result.warnings),
        "theta0": problem.theta0.tolist(),
        "manipulability": problem.manipulability,
        "cost": problem.cost,
    }


def report_catalog_nd(problem: Problem, result: CatalogND, *, as_json: bool) -> int:
    """Print the n ≥ 4 catalog (table, or JSON); exit status 0."""
    if as_json:
        dump_json(with_task(catalog_nd_record(problem, result), problem))
        return 0
    box = " × ".join(f"[{lo:.6g}, {hi:.6g}]" for lo, hi in result.box)
    print(problem.describe())
    print(f"periodic solutions with μ in {box}, cheapest first:")
    print(
        table(
            ["μ_f", "E [rad]", f"r [{cost_unit(problem.cost)}]", "‖θ̇(t₁) − θ̇(t₀)‖", "min σ(J)", "eq. 22 drawn in", "seeds"],
            [
                (
                    "(" + ", ".join(f"{v:.9g}" for v in s.solution.mu) + ")",
                    s.solution.E,
                    s.solution.r,
                    s.solution.velocity_mismatch,
                    s.solution.min_singular_value,
                    s.paper_attracting,
                    s.seeds,
                )
                for s in result.solutions
            ],
            digits=9,
        )
    )
    if result.class_reason:
        print(f"\nno homotopy classes: {result.class_reason}")
    print(f"\ncould be missed: {result.missed}")
    for w in result.warnings:
        print(f"warning: {w}")
    print(f"\n{len(result.solutions)} solutions; {result.shots} shots in {result.elapsed_s:.3f} s")
    return 0


@dataclasses.dataclass(frozen=True)
class CheaperCheck:
    """What `solve` learnt from the catalog about the solution it found."""

    record: dict[str, Any]
    """The JSON keys it adds: ``cheaper_known`` and ``catalog_check``."""
    note: str | None
    """A line for people, or None."""


def check_cheaper(problem: Problem, result: SearchResult, *, enabled: bool) -> CheaperCheck:
    """Run the catalog and say whether it knows a periodic solution cheaper than the search's.

    ``cheaper_known`` is the catalog's cheapest solution when the search did not close
    the cycle (any periodic solution beats none), or when the search converged and the
    cheapest catalogued solution is another one with a smaller r; otherwise null.
    """
    if not enabled:
        return CheaperCheck({"cheaper_known": None, "catalog_check": {"ran": False, "reason": "--no-catalog"}}, None)
    try:
        found = catalog(problem)
    except RedundancyError as exc:
        check = {"ran": False, "reason": f"the catalog cannot run here: {exc}"}
        return CheaperCheck({"cheaper_known": None, "catalog_check": check}, None)
    check = {
        "ran": True,
        "reason": None,
        "solutions": len(found.solutions),
        "elapsed_s": found.elapsed_s,
        "missed": getattr(found, "missed", None),
    }
    cheapest = min(found.solutions, key=lambda s: s.solution.r, default=None)
    if cheapest is None:
        return CheaperCheck({"cheaper_known": None, "catalog_check": check}, None)
    best = cheapest.solution
    best_mu = best.mu
    same = bool(np.abs(best_mu - result.mu_f).max() <= SAME_ROOT * (1.0 + float(np.abs(best_mu).max())))
    if result.converged and (same or best.r >= result.shot.solution.r):
        return CheaperCheck({"cheaper_known": None, "catalog_check": check}, None)
    known = {
        "mu_f": best_mu.tolist(),
        "r": best.r,
        "E": best.E,
        "homotopy_class": best.homotopy_class.value if best.homotopy_class is not None else None,
        "velocity_mismatch": best.velocity_mismatch,
    }
    mu_text = ", ".join(f"{v:.9g}" for v in best_mu)
    if result.converged:
        note = f"a cheaper periodic solution is known: μ_f = ({mu_text}) with r = {best.r:.6g}"
        note += f" (this one has r = {result.shot.solution.r:.6g})"
    else:
        note = "the search did not close the cycle, but the catalog knows a periodic solution: "
        note += f"μ_f = ({mu_text}) with r = {best.r:.6g}"
    return CheaperCheck({"cheaper_known": known, "catalog_check": check}, note)
