"""Cost of the n ≥ 4 catalog (the box search of ``core._catalog_nd``) against the n = 3 catalog.

Times, in one run, the n = 3 catalog of Task 1 (start A/B) as the baseline and the box
catalog of two 4-link arms on Task 1 (velocity and kinetic cost), and what `solve` adds
when it runs the catalog afterwards. CPU time (``time.process_time``) is reported beside
wall time, because the machine may be shared. Prints the solutions found, the seed
outcomes and the ratio to the baseline.

    python tests/benchmarks/bench_catalog_nd.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from redundancy_lab.core import PAPER, Arm, CircleTask, Problem, catalog, start_configuration


def _problem(links, theta1, cost, elbow="up") -> Problem:
    arm = Arm.create(list(links))
    task = CircleTask.create(1.0, 6.0)
    return Problem.create(arm, task, start_configuration(arm, task, np.asarray(theta1, dtype=float), elbow=elbow), cost=cost)


def _best(problem: Problem, repeats: int):
    catalog(problem)  # warm
    runs = []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        found = catalog(problem)
        runs.append((time.process_time() - cpu, time.perf_counter() - wall, found))
    return min(runs, key=lambda r: r[0])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    cases = [
        ("n=3 Task 1 A/B, velocity (baseline)", _problem(PAPER.lengths, PAPER.theta1_ab, "velocity")),
        ("n=4 l=(3,2.5,2,1) θ=(0.5,−0.5), velocity", _problem((3, 2.5, 2, 1), (0.5, -0.5), "velocity")),
        ("n=4 l=(2,2,2,2) θ=(0.4,π/4) down, kinetic", _problem((2, 2, 2, 2), (0.4, np.pi / 4), "kinetic", "down")),
        ("n=4 l=(3,2.5,2,1) θ=(π/4,−0.8), kinetic", _problem((3, 2.5, 2, 1), (np.pi / 4, -0.8), "kinetic")),
    ]
    base = None
    for name, problem in cases:
        cpu, wall, found = _best(problem, args.repeats)
        base = cpu if base is None else base
        extra = f", {found.promising} promising seeds: {found.outcomes}" if hasattr(found, "outcomes") else ""
        cheapest = min((s.solution.r for s in found.solutions), default=float("nan"))
        print(
            f"{name}: cpu {cpu * 1e3:.0f} ms (wall {wall * 1e3:.0f} ms, {cpu / base:.1f}× the baseline), "
            f"{found.shots} shots, {len(found.solutions)} solutions, cheapest r = {cheapest:.6g}{extra}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
