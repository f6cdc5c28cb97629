"""Newton on the return map against brute-force iteration for the local scheme's limit cycle (issue 7).

For each case on Task 1 from the A/B start (l = (3, 2.5, 2), m = 1, R = 1, C = 6, θ₁ = π/4,
θ₃ < 0) it times :func:`redundancy_lab.core.local_limit_cycle` (march along the start fiber, then
Newton with variational derivatives) and, in the same run, brute force: eq. (18) iterated cycle
after cycle (:func:`redundancy_lab.core.local_scheme`, the same DOP853 at rtol = atol = 1e-12) until
its a-posteriori error bound ‖θ_k − θ_{k−1}‖·λ/(1 − λ) is below --accuracy (λ the multiplier Newton
found). Both answers are then compared: Newton's θ* is accurate to its residual over 1 − λ
(about 1e-11), so "same accuracy" means the brute force reaches --accuracy in θ.

    python tests/benchmarks/bench_local_cycle.py [--accuracy 1e-9] [--max-cycles 1500] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from redundancy_lab.core import Arm, CircleTask, Problem, local_limit_cycle, local_scheme, start_configuration

CASES = (
    ("velocity", "none"),
    ("velocity", "manipulability"),
    ("velocity", "home"),
    ("kinetic", "none"),
)


def wrapped(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def brute_force(problem: Problem, gradient: str, lam: float, accuracy: float, max_cycles: int) -> tuple[np.ndarray, int, float]:
    """(θ_K, K, bound) of eq. (18) iterated until the bound ‖θ_K − θ_{K−1}‖·λ/(1−λ) < accuracy."""
    home = problem.theta0 if gradient == "home" else None
    factor = lam / (1.0 - lam) if lam < 1.0 else math.inf
    theta, start, k, bound = problem.theta0.copy(), problem, 0, math.inf
    while k < max_cycles:
        run = local_scheme(start, 10, gradient=gradient, home=home, samples_per_cycle=2)
        for c in run.cycles:
            k += 1
            bound = float(np.linalg.norm(wrapped(c.theta - theta))) * max(factor, 1.0)
            theta = c.theta
            if bound < accuracy:
                return theta, k, bound
        start = problem.with_start(theta)
    return theta, k, bound


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--accuracy", type=float, default=1e-9, help="target error of θ* for the brute force (rad)")
    ap.add_argument("--max-cycles", type=int, default=1500, help="give the brute force up after this many cycles")
    ap.add_argument("--json", action="store_true", help="machine-readable output")
    args = ap.parse_args(argv)

    arm = Arm.create((3.0, 2.5, 2.0))
    task = CircleTask.create(1.0, 6.0)
    theta0 = start_configuration(arm, task, math.pi / 4)
    rows = []
    for cost, gradient in CASES:
        problem = Problem.create(arm, task, theta0, cost=cost)
        tic = time.perf_counter()
        cycle = local_limit_cycle(problem, gradient=gradient)
        t_newton = time.perf_counter() - tic
        lam = float(np.max(np.abs(cycle.multipliers)))
        tic = time.perf_counter()
        theta_k, k, bound = brute_force(problem, gradient, lam, args.accuracy, args.max_cycles)
        t_brute = time.perf_counter() - tic
        rows.append(
            {
                "cost": cost,
                "gradient": gradient,
                "multiplier": lam,
                "newton_s": t_newton,
                "newton_cycles": cycle.cycles_integrated,
                "newton_closure": cycle.closure,
                "brute_s": t_brute,
                "brute_cycles": k,
                "brute_bound": bound,
                "difference": float(np.abs(wrapped(theta_k - cycle.theta0)).max()),
                "ratio": t_brute / t_newton,
            }
        )
    if args.json:
        json.dump(rows, sys.stdout)
        print()
        return 0
    print(f"Task 1, A/B start; brute force until its error bound < {args.accuracy:g} rad")
    head = f"{'cost':8}  {'gradient':14}  {'λ':>8}  {'Newton [s]':>10}  {'cycles':>6}  {'brute [s]':>9}  {'cycles':>6}"
    print(head + f"  {'|θ_brute − θ*|':>14}  {'brute/Newton':>12}")
    for r in rows:
        print(
            f"{r['cost']:8}  {r['gradient']:14}  {r['multiplier']:8.5f}  {r['newton_s']:10.3f}  {r['newton_cycles']:6d}  "
            f"{r['brute_s']:9.3f}  {r['brute_cycles']:6d}  {r['difference']:14.2e}  {r['ratio']:11.1f}×"
        )
    total_newton = sum(r["newton_s"] for r in rows)
    total_brute = sum(r["brute_s"] for r in rows)
    print(f"total: Newton {total_newton:.2f} s, brute force {total_brute:.2f} s, ratio {total_brute / total_newton:.1f}×")
    return 0


if __name__ == "__main__":
    sys.exit(main())
