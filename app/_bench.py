"""``redundancy-lab bench``: the compiled shooter against the naive baseline, in one run.

The baseline is what one would write first: one ``solve_ivp`` (DOP853, rtol 1e-12)
call per μ with ``np.linalg.pinv`` in the right-hand side (``core.reference_shoot``). Both
are timed here, now, on this machine, and reported as a ratio, so the number does
not depend on how busy a shared machine happens to be.

The truly periodic optimum of every class of Task 1 (A/B start, velocity cost) is timed
too, in CPU seconds (``time.process_time``: the machine may be shared), warm (kernel
compiled, one catalog shared by the classes, best of ``repeats``), and — when CasADi and
the repository's test-only collocation (``tests/collocation.py``) can be imported — the
periodic collocation's IPOPT solve of the same optimum (its N chosen by refinement and its
NLP built beforehand, both untimed), with the ratio. The collocation is never imported on
the product's runtime path: only here, optionally, from the source checkout. In the same run,
alternating with the class-by-class path, ``optimize_classes`` (every class in lockstep) is timed,
in CPU and wall seconds, with the ratio and whether r*, s* agree; and, once per class, the
step-by-step path ``optimize_scanned`` (continue_class, then each solve on its own: the path before
the lockstep one) as the baseline of the speed-up.
"""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from redundancy_lab.core import (
    PAPER,
    CircleTask,
    Problem,
    catalog,
    continue_class,
    optimize_classes,
    optimize_scanned,
    optimize_start,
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


OPTIMUM_TARGET_RATIO = 5.0
"""optimize-start must be at least this many times faster than the collocation, per class (issue 7)."""
OPTIMUM_TABLE_TARGET_S = 0.1
"""CPU seconds the optimum of all classes of Task 1 may take together, warm (issue 7)."""
SAME_R = 1e-10
"""optimize_classes and optimize_start agree when r* differs by at most this, relative (the direct solve's accuracy)."""
SAME_S = 1e-8
"""… and s* by at most this (rad)."""


def _collocation_module() -> ModuleType | None:
    """The test-only collocation (``tests/collocation.py`` of the source checkout), or None if it or CasADi is missing."""
    if importlib.util.find_spec("casadi") is None:
        return None
    path = Path(__file__).resolve().parents[1] / "tests" / "collocation.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location("_redundancy_lab_bench_collocation", path)
    if spec is None or spec.loader is None:
        return None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    try:
        spec.loader.exec_module(module)
    except Exception:  # an optional, test-only dependency: report it missing
        sys.modules.pop(spec.name, None)
        return None
    return module


def _cpu(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """(best CPU seconds over ``repeats`` calls, the last result)."""
    best, out = math.inf, None
    for _ in range(repeats):
        tic = time.process_time()
        out = fn()
        best = min(best, time.process_time() - tic)
    return best, out


def _cpu_wall(fn: Callable[[], Any], repeats: int) -> tuple[float, float, Any]:
    """(best CPU seconds, best wall seconds over ``repeats`` calls, the last result)."""
    cpu, wall, out = math.inf, math.inf, None
    for _ in range(repeats):
        tic, wtic = time.process_time(), time.perf_counter()
        out = fn()
        cpu, wall = min(cpu, time.process_time() - tic), min(wall, time.perf_counter() - wtic)
    return cpu, wall, out


def optimum_bench(*, repeats: int = 3, collocation: bool = True) -> dict[str, Any]:
    """Warm CPU time of ``optimize_start`` for every class of Task 1 (A/B start, velocity cost), and of the collocation.

    Returns a dict with ``classes`` (one row per class: ``class``, ``optimize_s``, ``r``, and, if the
    collocation ran, ``collocation_nodes``, ``collocation_s``, ``collocation_from_optimum_s``,
    ``collocation_dr``, ``ratio`` = collocation_s / optimize_s), ``table_s`` (the sum over the classes),
    ``catalog_s`` (the shared catalog, not in ``table_s``) and ``collocation`` (None, or why it did not run).
    """
    arm = PAPER.arm()
    task = CircleTask.create(1.0, 6.0)
    problem = Problem.create(arm, task, start_configuration(arm, task, np.pi / 4))
    catalog_s, listing = _cpu(lambda: catalog(problem), repeats)
    classes = list(listing.classes)
    for k in classes:  # warm-up
        optimize_start(problem, k, listing=listing)
    optimize_classes(problem, classes, listing=listing)
    module = _collocation_module() if collocation else None
    why = None if module is not None else ("collocation not installed (needs casadi and tests/collocation.py)")
    rows: list[dict[str, Any]] = []
    # the new path (one joint scan for every class) and the old one (class by class), in this run, alternating
    joint_s, joint_wall_s, joint = math.inf, math.inf, None
    old_wall: dict[int, float] = {k: math.inf for k in classes}
    old_cpu: dict[int, float] = {k: math.inf for k in classes}
    singles: dict[int, Any] = {}
    for _ in range(repeats):
        c, w, joint = _cpu_wall(lambda: optimize_classes(problem, classes, listing=listing), 1)
        joint_s, joint_wall_s = min(joint_s, c), min(joint_wall_s, w)
        for k in classes:
            c, w, singles[k] = _cpu_wall(lambda k=k: optimize_start(problem, k, listing=listing), 1)
            old_cpu[k], old_wall[k] = min(old_cpu[k], c), min(old_wall[k], w)
    assert joint is not None
    scanned_cpu: dict[int, float] = {}
    for k in classes:  # the step-by-step path, the baseline (one call each, after a warm-up)
        optimize_scanned(problem, k, listing=listing)
        scanned_cpu[k], _ = _cpu(lambda k=k: optimize_scanned(problem, k, listing=listing), 1)
    per_class_joint = joint_s / max(1, len(classes))
    for k in classes:
        seconds, result = old_cpu[k], singles[k]
        star, given = result.optimum.point, result.given
        together = joint[k].optimum.point
        same = abs(together.solution.r - star.solution.r) <= SAME_R * abs(star.solution.r) and (
            abs(math.remainder(together.s - star.s, 2 * math.pi)) <= SAME_S
        )
        row: dict[str, Any] = {
            "class": k,
            "optimize_s": seconds,
            "optimize_wall_s": old_wall[k],
            "joint_share_s": per_class_joint,
            "joint_same": bool(same),
            "r": star.solution.r,
            "scanned_s": scanned_cpu[k],
            "scanned_speedup": scanned_cpu[k] / seconds,
        }
        if module is not None:
            at_star = problem.with_start(star.solution.theta0)
            at_given = problem.with_start(given.solution.theta0)
            try:
                ref = module.refined(
                    problem, lambda n, at=at_star, mu=star.solution.mu: module.seed_from(at, mu, n), r_tol=1e-9, theta_tol=1e-7
                )
            except Exception as exc:  # the oracle may not resolve a class: say so in the row
                row["collocation_error"] = str(exc)[:200]
                rows.append(row)
                continue
            nlp = module.cached_collocation(problem, ref.nodes)
            seed_given = module.seed_from(at_given, given.solution.mu, ref.nodes)
            seed_star = module.seed_from(at_star, star.solution.mu, ref.nodes)
            colloc_s, from_given = _cpu(lambda nlp=nlp, seed=seed_given: nlp.solve(seed), 1)
            star_s, from_star = _cpu(lambda nlp=nlp, seed=seed_star: nlp.solve(seed), repeats)
            row.update(
                collocation_nodes=ref.nodes,
                collocation_s=colloc_s,
                collocation_iterations=from_given.iterations,
                collocation_success=bool(from_given.success),
                collocation_from_optimum_s=star_s,
                collocation_dr=abs(from_star.r - star.solution.r),
                collocation_dtheta0=float(np.abs(from_star.theta0 - star.solution.theta0).max()),
                ratio=colloc_s / seconds,
                ratio_from_optimum=star_s / seconds,
                joint_ratio=colloc_s / per_class_joint,
                joint_ratio_from_optimum=star_s / per_class_joint,
            )
        rows.append(row)
    table_s = float(sum(row["optimize_s"] for row in rows))
    return {
        "classes": rows,
        "table_s": table_s,
        "table_wall_s": float(sum(old_wall.values())),
        "joint_table_s": joint_s,
        "joint_table_wall_s": joint_wall_s,
        "joint_speedup": table_s / joint_s,
        "scanned_table_s": float(sum(scanned_cpu.values())),
        "catalog_s": catalog_s,
        "collocation": why,
    }


def _optimum_lines(report: dict[str, Any]) -> list[str]:
    lines = ["periodic optimum (optimize-start) of every class of Task 1, A/B start, velocity cost, warm CPU time:"]
    for row in report["classes"]:
        line = (
            f"  class {row['class']:+d}: {row['optimize_s'] * 1e3:7.1f} ms  (r* = {row['r']:.10g}; step by step "
            f"{row['scanned_s'] * 1e3:.1f} ms, {row['scanned_speedup']:.1f}× faster now)"
        )
        if "ratio" in row:
            line += (
                f"; collocation N = {row['collocation_nodes']}: {row['collocation_s'] * 1e3:.1f} ms from the given start, "
                f"{row['collocation_from_optimum_s'] * 1e3:.1f} ms from the optimum; "
                f"ratio {row['ratio']:.1f}× ({row['ratio_from_optimum']:.1f}× from the optimum; goal ≥ {OPTIMUM_TARGET_RATIO:g}×)"
            )
        elif "collocation_error" in row:
            line += f"; collocation failed: {row['collocation_error']}"
        lines.append(line)
    lines.append(
        f"  all classes: {report['table_s'] * 1e3:.1f} ms (goal ≤ {OPTIMUM_TABLE_TARGET_S * 1e3:.0f} ms; step by step "
        f"{report['scanned_table_s'] * 1e3:.1f} ms); "
        f"with the shared catalog {(report['table_s'] + report['catalog_s']) * 1e3:.1f} ms"
    )
    same = all(row["joint_same"] for row in report["classes"])
    line = (
        f"  all classes at once (optimize_classes: every class in lockstep): "
        f"{report['joint_table_s'] * 1e3:.1f} ms CPU, {report['joint_table_wall_s'] * 1e3:.1f} ms wall, against "
        f"{report['table_s'] * 1e3:.1f} ms CPU, {report['table_wall_s'] * 1e3:.1f} ms wall class by class: "
        f"{report['joint_speedup']:.2f}× (same run; r*, s* {'the same' if same else 'DIFFER'} to {SAME_R:g} relative, {SAME_S:g})"
    )
    ratios = [row["joint_ratio"] for row in report["classes"] if "joint_ratio" in row]
    if ratios:
        line += f"; vs collocation per class (its share of the table): {min(ratios):.1f}×–{max(ratios):.1f}×"
    lines.append(line)
    if report["collocation"] is not None:
        lines.append(f"  {report['collocation']}")
    return lines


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
    optimum = optimum_bench(repeats=repeats)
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
        "optimum_classes": optimum["classes"],
        "optimum_table_s": optimum["table_s"],
        "optimum_joint_table_s": optimum["joint_table_s"],
        "optimum_joint_table_wall_s": optimum["joint_table_wall_s"],
        "optimum_joint_speedup": optimum["joint_speedup"],
        "optimum_catalog_s": optimum["catalog_s"],
        "optimum_collocation": optimum["collocation"],
        "extra": [
            f"catalog of every periodic solution in [−M_m, M_m]: {catalog_s * 1e3:.0f} ms ({len(found.solutions)} solutions)",
            f"continuation of class 0 around the start fiber: {step_s * 1e3:.1f} ms per step "
            f"(mean of {len(followed.step_times)})",
            f"a second process: import to first solved shot in {start:.2f} s (compilation cached on disk)",
            *_optimum_lines(optimum),
        ],
    }
