"""``redundancy-lab bench``: the compiled shooter against the naive baseline, in one run.

The baseline is what one would write first: one ``solve_ivp`` (DOP853, rtol 1e-12)
call per μ with ``np.linalg.pinv`` in the right-hand side (``core.reference_shoot``). Both
are timed here, now, on this machine, and reported as a ratio, so the number does
not depend on how busy a shared machine happens to be.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from redundancy_lab.core import (
    PAPER,
    CircleTask,
    Problem,
    catalog,
    continue_class,
    reference_shoot,
    shoot,
    start_configuration,
    sweep,
)

_START_SNIPPET = (
    "import time, math; t = time.perf_counter()\n"
    "from redundancy_lab.core import Arm, CircleTask, Problem, shoot, start_configuration\n"
    "arm = Arm.create([3, 2.5, 2]); task = CircleTask.create(1, 6)\n"
    "p = Problem.create(arm, task, start_configuration(arm, task, math.pi / 4))\n"
    "shoot(p, 0.0); print(time.perf_counter() - t)\n"
)


BENCH_DISCS = [[2.5, 3.0, 0.6], [5.0, 2.0, 0.4]]
"""The two obstacle discs of the timed obstacle-potential sweep (near Task 1's motions)."""


def _row(path: str, shots: int, total: float) -> dict[str, Any]:
    return {
        "path": path,
        "shots": shots,
        "total_s": total,
        "per_shot_us": 1e6 * total / shots,
        "shots_per_s": shots / total,
    }


def second_process_start() -> float:
    """Seconds from a new interpreter's first import to its first solved shot (warm cache)."""
    out = subprocess.run([sys.executable, "-c", _START_SNIPPET], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def bench(
    *, samples: int = 2001, naive_samples: int = 6, repeats: int = 3, progress: Callable[[float], None] | None = None
) -> dict[str, Any]:
    """Time the fast sweep (best of ``repeats``) and the naive baseline on Task 1."""
    arm = PAPER.arm()
    task = CircleTask.create(1.0, 6.0)
    theta0 = start_configuration(arm, task, np.pi / 4)
    rows = []
    fast: dict[str, float] = {}
    costs: dict[str, dict[str, Any]] = {
        "velocity": {"cost": "velocity"},
        "kinetic": {"cost": "kinetic"},
        "weighted": {"cost": "weighted", "weight_matrix": (np.eye(3) + 1.0).ravel()},
        "manipulability": {"cost": "velocity", "rho": -0.2, "potential": "manipulability"},
        "obstacles": {"cost": "velocity", "rho": 0.5, "potential": "obstacles", "obstacles": BENCH_DISCS},
    }
    for i, (name, kwargs) in enumerate(costs.items()):
        problem = Problem.create(arm, task, theta0, **kwargs)
        shoot(problem, 0.0)  # compile (or load the cache) outside the timing
        best = min(sweep(problem, samples=samples).elapsed_s for _ in range(repeats))
        fast[name] = best / samples
        label = name if name in ("velocity", "kinetic", "weighted") else f"velocity + ρ·{name}"
        ratio_text = "" if name == "velocity" else f" ({fast['velocity'] / fast[name]:.2f} × velocity)"
        rows.append(_row(f"compiled DOP853 sweep, {label}{ratio_text}", samples, best))
        if progress is not None:
            progress(0.6 * (i + 1) / len(costs))
    problem = Problem.create(arm, task, theta0)
    mus = np.linspace(-problem.manipulability, problem.manipulability, naive_samples)
    tic = time.perf_counter()
    for k, mu in enumerate(mus):
        reference_shoot(problem.theta0, problem.theta_dot0(mu), arm.lengths, arm.masses, task.radius, False)
        if progress is not None:
            progress(0.6 + 0.35 * (k + 1) / naive_samples)
    naive = time.perf_counter() - tic
    rows.append(_row("naive: solve_ivp + np.linalg.pinv per μ, velocity", naive_samples, naive))
    catalog(problem)  # warm up the catalog's own compiled paths
    tic = time.perf_counter()
    found = catalog(problem)
    catalog_s = time.perf_counter() - tic
    followed = continue_class(problem, mu0=0.0, steps=72)
    step_s = float(np.mean(followed.step_times))
    start = second_process_start()
    if progress is not None:
        progress(1.0)
    ratio = (naive / naive_samples) / fast["velocity"]
    return {
        "title": f"Task 1, {samples}-sample sweep over [−M_m, M_m], one core, accuracy ≤ 1e-8 in θ(t₁)",
        "rows": rows,
        "fast_s_per_shot": fast["velocity"],
        "fast_shots_per_s": 1.0 / fast["velocity"],
        "fast_kinetic_shots_per_s": 1.0 / fast["kinetic"],
        "fast_weighted_shots_per_s": 1.0 / fast["weighted"],
        "fast_manipulability_shots_per_s": 1.0 / fast["manipulability"],
        "fast_obstacles_shots_per_s": 1.0 / fast["obstacles"],
        "naive_s_per_shot": naive / naive_samples,
        "naive_shots_per_s": naive_samples / naive,
        "ratio": ratio,
        "second_process_start_s": start,
        "catalog_s": catalog_s,
        "catalog_solutions": len(found.solutions),
        "continuation_step_s": step_s,
        "extra": [
            f"catalog of every periodic solution in [−M_m, M_m]: {catalog_s * 1e3:.0f} ms ({len(found.solutions)} solutions)",
            f"continuation of class 0 around the start fiber: {step_s * 1e3:.1f} ms per step "
            f"(mean of {len(followed.step_times)})",
            f"a second process: import to first solved shot in {start:.2f} s (compilation cached on disk)",
        ],
    }
