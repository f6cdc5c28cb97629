"""Recompute every number the paper prints (the table of the README's "Conventions" section).

Each number is recomputed twice: from the start configuration as printed (rounded
to 4–5 digits, so the tip misses (5, 0) by ~1e-4) and from the exact one
(θ₁ = π/4 or −0.15π, elbow up). Nothing here is typed in except the printed values
themselves, which are only compared against.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from redundancy_lab.core import PAPER, Problem, catalog, cost_along, search, start_configuration, trajectory

EXCURSION_SAMPLES = 2001
"""Samples of θ₁(t) over one period for the excursion max − min of joint one (Fig. 6)."""
PRINTED_START_TOLERANCE = 1e-3
"""Allowed tip miss for the paper's rounded θ(t₀) (they miss (5, 0) by ~1e-4)."""


def _decimals(printed: str) -> int:
    return len(printed.split(".")[1]) if "." in printed else 0


def _row(
    what: str, printed: str | list[str], from_printed: Any, from_exact: Any, *, rel: float | None = None, note: str = ""
) -> dict[str, Any]:
    """One table row; ``within_rounding`` compares exact − printed with the printed precision."""
    printed_list = [printed] if isinstance(printed, str) else printed
    p_vals = np.array([float(p) for p in printed_list])
    exact = np.atleast_1d(np.asarray(from_exact, dtype=float))
    diff = exact - p_vals
    if rel is None:
        tol = np.array([0.5 * 10.0 ** -_decimals(p) for p in printed_list])
        within = bool(np.all(np.abs(diff) <= tol * (1 + 1e-9)))
    else:
        within = bool(np.all(np.abs(diff) <= rel * np.abs(p_vals)))
    scalar = isinstance(printed, str)
    return {
        "what": what,
        "printed": float(p_vals[0]) if scalar else p_vals.tolist(),
        "from_printed": from_printed,
        "from_exact": float(exact[0]) if scalar else exact.tolist(),
        "difference": float(diff[0]) if scalar else float(np.abs(diff).max()),
        "within_rounding": within,
        "note": note or ("✓ printed digits" if within else "✗ beyond the rounding"),
    }


def reproduce(progress: Callable[[float], None] | None = None) -> dict[str, Any]:
    """The full comparison as a JSON-able dict (``rows`` and ``velocity_mismatch``)."""
    arm = PAPER.arm()
    task = PAPER.task()
    starts = {
        "AB": ([f"{v:g}" for v in PAPER.printed_theta0_ab], PAPER.theta1_ab),
        "CD": ([f"{v:g}" for v in PAPER.printed_theta0_cd], PAPER.theta1_cd),
    }
    rows: list[dict[str, Any]] = []
    mismatch: list[dict[str, Any]] = []
    steps = 13
    done = 0

    def tick() -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done / steps)

    problems: dict[tuple[str, str, str], Problem] = {}
    for key, (printed, theta1) in starts.items():
        exact = start_configuration(arm, task, theta1, elbow="up")
        for cost in ("velocity", "kinetic"):
            problems[(key, "printed", cost)] = Problem.create(
                arm, task, [float(v) for v in printed], cost=cost, start_tolerance=PRINTED_START_TOLERANCE
            )
            problems[(key, "exact", cost)] = Problem.create(arm, task, exact, cost=cost)
        p_pr, p_ex = problems[(key, "printed", "velocity")], problems[(key, "exact", "velocity")]
        miss = float(np.linalg.norm(arm.tip(p_pr.theta0) - task.start_point))
        label = "A, B" if key == "AB" else "C, D"
        rows.append(
            _row(
                f"θ(t₀) of {label}",
                printed,
                f"tip misses (5, 0) by {miss:.2g}",
                exact,
                note=f"exact: θ₁ = {'π/4' if key == 'AB' else '−0.15π'}, θ₃ < 0",
            )
        )
        mm = "15.24" if key == "AB" else "9.85"
        rows.append(_row(f"M_m at the {label} start", mm, p_pr.manipulability, p_ex.manipulability))
        z = ["0.317", "-0.644", "0.696"] if key == "AB" else ["0.4843", "-0.5366", "-0.6910"]
        rows.append(_row(f"Z at the {label} start", z, p_pr.Z[:, 0].round(6).tolist(), p_ex.Z[:, 0]))
        tick()

    cases = [
        ("A", "AB", 0.0, "-0.0345"),
        ("B", "AB", 5.0, "4.88272"),
        ("C", "CD", 0.0, "-0.004345"),
        ("D", "CD", -6.0, "-6.4765"),
    ]
    solutions: dict[str, Any] = {}
    for name, key, mu0, printed in cases:
        res_pr = search(problems[(key, "printed", "velocity")], mu0, sigma=0.5)
        res_ex = search(problems[(key, "exact", "velocity")], mu0, sigma=0.5)
        solutions[name] = res_ex
        note = ""
        if name == "D":
            note = "✗ −6.47615 (known: see README)"
        rows.append(
            _row(f"{name}: μ_f (μ₀ = {mu0:g}, σ = 0.5)", printed, float(res_pr.mu_f[0]), float(res_ex.mu_f[0]), note=note)
        )
        mismatch.append(
            {
                "solution": name,
                "mu_f": float(res_ex.mu_f[0]),
                "E": res_ex.shot.solution.E,
                "status": res_ex.status,
                "velocity_mismatch": res_ex.shot.solution.velocity_mismatch,
            }
        )
        tick()

    kin_pr = search(problems[("AB", "printed", "kinetic")], 0.0, sigma=0.5)
    kin_ex = search(problems[("AB", "exact", "kinetic")], 0.0, sigma=0.5)
    rows.append(_row("kinetic energy: μ_f (A start, μ₀ = 0)", "0.00971", float(kin_pr.mu_f[0]), float(kin_ex.mu_f[0])))
    kinetic_note = "≈0.7 % high (known: see README)"
    rows.append(
        _row("kinetic energy: its cost r", "35.088", kin_pr.shot.solution.r, kin_ex.shot.solution.r, rel=0.01, note=kinetic_note)
    )
    tick()
    a_pr = search(problems[("AB", "printed", "velocity")], 0.0, sigma=0.5)
    along_pr = cost_along(problems[("AB", "printed", "velocity")], a_pr.mu_f, "kinetic")
    along_ex = cost_along(problems[("AB", "exact", "velocity")], solutions["A"].mu_f, "kinetic")
    rows.append(_row("kinetic energy along solution A", "36.824", along_pr, along_ex, rel=0.01, note=kinetic_note))
    mismatch.append(
        {
            "solution": "kinetic (Fig. 6)",
            "mu_f": float(kin_ex.mu_f[0]),
            "E": kin_ex.shot.solution.E,
            "status": kin_ex.status,
            "velocity_mismatch": kin_ex.shot.solution.velocity_mismatch,
        }
    )
    # Fig. 6's remark ("the motions of joint one have moved much less than that of
    # solution A") as numbers: max − min of θ₁ over one period, from the exact start.
    excursion: dict[str, Any] = {}
    for label, prob, mu in (
        ("A", problems[("AB", "exact", "velocity")], solutions["A"].mu_f),
        ("kinetic (Fig. 6)", problems[("AB", "exact", "kinetic")], kin_ex.mu_f),
    ):
        _, theta, _, _ = trajectory(prob, mu, samples=EXCURSION_SAMPLES)
        first = theta[:, 0]
        excursion[label] = {
            "mu_f": float(np.ravel(mu)[0]),
            "theta1_min": float(np.min(first)),
            "theta1_max": float(np.max(first)),
            "excursion": float(np.max(first) - np.min(first)),
        }
    excursion["ratio_kinetic_to_A"] = excursion["kinetic (Fig. 6)"]["excursion"] / excursion["A"]["excursion"]
    tick()

    found_pr = catalog(problems[("AB", "printed", "velocity")])
    found_ex = catalog(problems[("AB", "exact", "velocity")])
    mus_pr = sorted(float(s.solution.mu[0]) for s in found_pr.solutions)
    mus_ex = sorted(float(s.solution.mu[0]) for s in found_ex.solutions)
    near = ["-10.5", "-5", "0", "5", "10.5"]
    nearest = [min(mus_ex, key=lambda m, t=float(t): abs(m - t)) for t in near] if mus_ex else [math.nan] * 5
    rows.append(
        {
            "what": "periodic solutions along Fig. 2 (A/B start)",
            "printed": [float(v) for v in near],
            "from_printed": [round(m, 5) for m in mus_pr],
            "from_exact": [round(m, 5) for m in mus_ex],
            "difference": float(np.max(np.abs(np.array(nearest) - np.array([float(v) for v in near])))),
            "within_rounding": bool(np.all(np.abs(np.array(nearest) - np.array([float(v) for v in near])) < 0.5)),
            "note": "catalog of [−M_m, M_m]",
        }
    )
    tick()
    return {
        "title": "The paper's numbers recomputed (Task 1: l = (3, 2.5, 2), R = 1, C = 6; t₁ − t₀ = 1)",
        "rows": rows,
        "velocity_mismatch": mismatch,
        "joint_one_excursion": excursion,
    }
