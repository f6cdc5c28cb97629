"""Speed of the truly periodic optimum of every class of Task 1 (issue 7, items 3 and 6).

For each class K of the catalog at the A/B start (l = (3, 2.5, 2), R = 1, C = 6,
θ₁ = π/4, elbow up), warm (kernel compiled, one catalog shared by all classes):

* ``optimize_start``: the whole optimum (scan round the fiber, direct solves, checks);
* ``scan``: its continuation once round the fiber alone (the baseline: what every
  class costs before any refinement);
* ``direct``: the direct periodic solve (:func:`core._periodic.solve_periodic`) alone,
  from the class's solution at the given start (catalog μ_f, given s).

Both wall and CPU time (``time.process_time``) are printed: the machine may be shared, so the
CPU time is the one to compare with issue 7's goal (all classes together ≤ 0.1 s, warm). The
shared catalog is timed too and reported beside the table, not in it. ``redundancy-lab bench``
reports the same table against the collocation. The last line compares the old path (class by
class) with ``optimize_classes`` (one joint scan of the fiber for all classes) in the same run.

    python tests/benchmarks/bench_periodic.py [--cost velocity|kinetic] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import time

from redundancy_lab.core import (
    Arm,
    CircleTask,
    Problem,
    catalog,
    continue_class,
    fiber_coordinate,
    optimize_classes,
    optimize_start,
    scan_classes,
    start_configuration,
)
from redundancy_lab.core._optimum import SCAN_STEPS, SEARCH_TOL
from redundancy_lab.core._periodic import solve_periodic


def timed(fn, repeats: int) -> tuple[float, float, object]:
    """(best wall s, best CPU s, last result) over ``repeats`` calls."""
    wall, cpu, out = math.inf, math.inf, None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        wall, cpu = min(wall, time.perf_counter() - w), min(cpu, time.process_time() - c)
    return wall, cpu, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cost", choices=("velocity", "kinetic"), default="velocity")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    arm = Arm.create([3.0, 2.5, 2.0])
    task = CircleTask.create(1.0, 6.0)
    problem = Problem.create(arm, task, start_configuration(arm, task, math.pi / 4), cost=args.cost)
    s0 = fiber_coordinate(arm, task, problem.theta0)
    _, c_catalog, listing = timed(lambda: catalog(problem), args.repeats)
    classes = list(listing.classes)
    for k in classes:  # warm-up
        optimize_start(problem, k, listing=listing)
    print(f"Task 1, {args.cost} cost, A/B start: classes {classes}; best of {args.repeats}, seconds wall / CPU")
    print(f"{'K':>3}  {'optimize_start':>17}  {'scan (' + str(SCAN_STEPS) + ' steps)':>17}  {'direct solve':>17}  {'r*':>16}")
    totals = [0.0, 0.0]
    for k in classes:
        mu = min(listing.by_class(k), key=lambda sol: sol.solution.r).solution.mu[0]
        w_all, c_all, result = timed(lambda k=k: optimize_start(problem, k, listing=listing), args.repeats)
        w_scan, c_scan, _ = timed(
            lambda k=k: continue_class(problem, klass=k, steps=SCAN_STEPS, tol=SEARCH_TOL, listing=listing), args.repeats
        )
        w_dir, c_dir, _ = timed(lambda mu=mu: solve_periodic(problem, s0, mu), args.repeats)
        totals[0] += w_all
        totals[1] += c_all
        print(
            f"{k:>3}  {w_all:8.3f}/{c_all:8.3f}  {w_scan:8.3f}/{c_scan:8.3f}  {w_dir:8.3f}/{c_dir:8.3f}  "
            f"{result.optimum.point.solution.r:16.10f}"
        )
    print(
        f"all classes: optimize_start {totals[0]:.3f} s wall, {totals[1]:.3f} s CPU (goal ≤ 0.1 s CPU); "
        f"the shared catalog {c_catalog:.3f} s CPU more"
    )
    # the new path: one joint scan for every class (optimize_classes), against the old one, alternating in this run
    optimize_classes(problem, classes, listing=listing)  # warm-up
    old, new, old_scan, new_scan = [math.inf] * 2, [math.inf] * 2, [math.inf] * 2, [math.inf] * 2
    joint = {}
    for _ in range(args.repeats):
        w, c, joint = timed(lambda: optimize_classes(problem, classes, listing=listing), 1)
        new = [min(new[0], w), min(new[1], c)]
        w = c = 0.0
        for k in classes:
            w1, c1, _ = timed(lambda k=k: optimize_start(problem, k, listing=listing), 1)
            w, c = w + w1, c + c1
        old = [min(old[0], w), min(old[1], c)]
        w, c, _ = timed(lambda: scan_classes(problem, classes, steps=SCAN_STEPS, tol=SEARCH_TOL, listing=listing), 1)
        new_scan = [min(new_scan[0], w), min(new_scan[1], c)]
        w = c = 0.0
        for k in classes:
            w1, c1, _ = timed(lambda k=k: continue_class(problem, klass=k, steps=SCAN_STEPS, tol=SEARCH_TOL, listing=listing), 1)
            w, c = w + w1, c + c1
        old_scan = [min(old_scan[0], w), min(old_scan[1], c)]
    print(
        f"all classes, old path (optimize_start class by class) vs new (optimize_classes, one joint scan), same run: "
        f"{old[0]:.3f}/{old[1]:.3f} → {new[0]:.3f}/{new[1]:.3f} s wall/CPU ({old[1] / new[1]:.2f}× CPU); "
        f"scans alone {old_scan[0]:.3f}/{old_scan[1]:.3f} → {new_scan[0]:.3f}/{new_scan[1]:.3f} "
        f"({old_scan[1] / new_scan[1]:.2f}× CPU); "
        f"per class {new[1] / len(classes):.3f} s CPU; r* {[round(joint[k].optimum.point.solution.r, 10) for k in classes]}"
    )


if __name__ == "__main__":
    main()
