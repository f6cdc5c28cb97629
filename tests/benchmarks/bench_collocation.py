"""optimize_start against periodic Fourier collocation (CasADi + IPOPT), per homotopy class (issue 7 item 6).

On Task 1 from the A/B start (l = (3, 2.5, 2), m = 1, R = 1, C = 6, θ₁ = π/4, θ₃ < 0), for both
costs and every class the catalog lists, one run times:

* ``optimize_start`` warm (the compiled kernel loaded by a first, untimed call), and
* the collocation of ``tests/collocation.py`` warm: N is first chosen by refinement (untimed; the
  smallest N of its ladder whose r and θ₀ agree with the previous N to 1e-9 and 1e-7, seeded 0.05
  along the fiber from the optimum), the NLP is
  built once per cost and N (untimed), then IPOPT's solve alone is timed, seeded from the class's
  periodic solution at the given start (as the test does) and, separately, from optimize_start's
  optimum;

and prints a table with the ratio optimize_start / collocation and the agreement in r and θ₀.
Classes optimize_start cannot solve today are listed with its message.

    python tests/benchmarks/bench_collocation.py [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from redundancy_lab.core import (
    Arm,
    CircleTask,
    Problem,
    RedundancyError,
    catalog,
    optimize_start,
    start_configuration,
)
from redundancy_lab.core._optimum import periodic_at
from tests.collocation import Unresolved, cached_collocation, refined, seed_from


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="machine-readable output")
    args = ap.parse_args(argv)

    arm = Arm.create((3.0, 2.5, 2.0))
    task = CircleTask.create(1.0, 6.0)
    theta0 = start_configuration(arm, task, math.pi / 4)
    rows = []
    for cost in ("velocity", "kinetic"):
        problem = Problem.create(arm, task, theta0, cost=cost)
        optimize_start(problem, 0)  # warm: compile or load the kernel
        classes = list(catalog(problem).classes)
        for klass in classes:
            row: dict = {"cost": cost, "class": klass, "nodes": 0}
            tic = time.perf_counter()
            try:
                result = optimize_start(problem, klass)
            except RedundancyError as exc:
                row.update(optimize_s=time.perf_counter() - tic, error=str(exc))
                rows.append(row)
                continue
            row["optimize_s"] = time.perf_counter() - tic
            star, given = result.optimum.point, result.given
            near = periodic_at(problem, star.s + 0.05, star.solution.mu)
            if near is None:
                row.update(error="no periodic solution at s* + 0.05 to seed the refinement")
                rows.append(row)
                continue
            at_near = problem.with_start(near.solution.theta0)
            try:
                ref = refined(
                    problem, lambda n, at=at_near, mu=near.solution.mu: seed_from(at, mu, n), r_tol=1e-9, theta_tol=1e-7
                )
            except Unresolved as exc:
                row.update(error=f"collocation unresolved up to N = 256 ({exc})"[:200])
                rows.append(row)
                continue
            nodes = ref.nodes
            nlp = cached_collocation(problem, nodes)
            row["nodes"] = nodes
            from_given = nlp.solve(seed_from(problem.with_start(given.solution.theta0), given.solution.mu, nodes))
            from_star = nlp.solve(seed_from(problem.with_start(star.solution.theta0), star.solution.mu, nodes))
            nearest = min(result.minima, key=lambda m: abs(m.point.solution.r - from_given.r))
            row.update(
                r=star.solution.r,
                collocation_s=from_given.solve_s,
                collocation_iterations=from_given.iterations,
                collocation_status=from_given.status,
                collocation_from_optimum_s=from_star.solve_s,
                dr=abs(from_star.r - star.solution.r),
                dtheta0=float(np.abs(from_star.theta0 - star.solution.theta0).max()),
                from_given_r=from_given.r,
                from_given_dr=abs(from_given.r - nearest.point.solution.r),
                from_given_dtheta0=float(np.abs(from_given.theta0 - nearest.point.solution.theta0).max()),
                ratio=row["optimize_s"] / from_given.solve_s,
            )
            rows.append(row)
    if args.json:
        json.dump(rows, sys.stdout)
        print()
        return 0
    print("Task 1, A/B start: warm optimize_start vs warm collocation solve (seeded at the given start)")
    print(
        f"{'cost':8}  {'class':>5}  {'N':>4}  {'optimize [s]':>12}  {'colloc [s]':>10}  {'iters':>5}  "
        f"{'ratio opt/col':>13}  {'|Δr*|':>8}  {'|Δθ₀*|':>8}  r*"
    )
    for row in rows:
        if "error" in row:
            failed = f"failed: {row['error'][:90]}"
            print(f"{row['cost']:8}  {row['class']:5d}  {'':4}  {row['optimize_s']:12.2f}  {failed}")
            continue
        print(
            f"{row['cost']:8}  {row['class']:5d}  {row['nodes']:4d}  {row['optimize_s']:12.2f}  {row['collocation_s']:10.3f}  "
            f"{row['collocation_iterations']:5d}  {row['ratio']:12.1f}×  {row['dr']:8.1e}  {row['dtheta0']:8.1e}  {row['r']:.10f}"
        )
    done = [r for r in rows if "error" not in r]
    if done:
        t_opt = sum(r["optimize_s"] for r in done)
        t_col = sum(r["collocation_s"] for r in done)
        print(
            f"classes solved by both: {len(done)}; total optimize_start {t_opt:.2f} s, "
            f"collocation {t_col:.2f} s, ratio {t_opt / t_col:.1f}×"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
