"""Cost of a `track` step against a fresh search at each parameter value (a script, not a test).

For each case a periodic solution of the paper's arm (l = (3, 2.5, 2), start θ₁ = π/4,
elbow up) is tracked (:func:`core.track`); then, at every parameter value the track
visited, a fresh search is run as `solve` runs it (the paper's iteration, eqs. 21–22,
from the same μ₀) and labelled with its homotopy class (the track labels every point
too). Both are timed in the same run, warm; the ratio is mean track step / mean
fresh search. The table also says how often the fresh search found a *different*
solution (another class, or none): what tracking is for.

    python tests/benchmarks/bench_track.py [--json] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any

import numpy as np

from redundancy_lab.core import PAPER, Arm, CircleTask, Problem, homotopy_class, search, start_configuration, track

CASES: tuple[tuple[str, float, float, str, float, float], ...] = (
    ("A: C 6 → 5.5", 1.0, 6.0, "center", 5.5, 0.0),
    ("B: C 6 → 5.5", 1.0, 6.0, "center", 5.5, 5.0),
    ("A: R 1 → 1.5 (C = 5.5)", 1.0, 5.5, "radius", 1.5, 0.0),
    ("class +2: R 1.2 → 1.3", 1.2, 6.0, "radius", 1.3, -7.606),
)
"""(label, R, C, parameter, target, μ₀)."""


def _problem(param: str, value: float, radius: float, center: float) -> Problem:
    arm = PAPER.arm()
    if param == "radius":
        radius = value
    elif param == "center":
        center = value
    else:
        lengths = list(PAPER.lengths)
        lengths[int(param[-1]) - 1] = value
        arm = Arm.create(lengths)
    task = CircleTask.create(radius, center)
    return Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab, elbow="up"))


def _fresh(param: str, values: np.ndarray, radius: float, center: float, mu0: float, klass: int) -> tuple[float, int]:
    """(mean seconds per fresh search + class label, how many landed on another class or did not converge)."""
    problems = [_problem(param, v, radius, center) for v in values]
    times: list[float] = []
    other = 0
    for problem in problems:
        tic = time.perf_counter()
        result = search(problem, mu0)
        label = homotopy_class(problem, result.shot).value if result.converged else None
        times.append(time.perf_counter() - tic)
        other += label != klass
    return statistics.fmean(times), other


def bench(repeats: int) -> dict[str, Any]:
    """Every case, best of ``repeats`` for both timings."""
    rows = []
    track(_problem("center", 6.0, 1.0, 6.0), "center", 5.95)  # compile or load the kernel outside the timing
    for label, radius, center, param, to, mu0 in CASES:
        start = _problem(param, radius if param == "radius" else center, radius, center)
        steps, fresh, shots = [], [], 0
        other = 0
        path = None
        for _ in range(repeats):
            path = track(start, param, to, mu0=mu0)
            steps.append(float(np.mean(path.step_times)))
            shots = path.shots
        assert path is not None
        values = path.param_values[1:]
        for _ in range(repeats):
            mean, other = _fresh(param, values, radius, center, mu0, path.homotopy_class)
            fresh.append(mean)
        rows.append(
            {
                "case": label,
                "class": path.homotopy_class,
                "complete": path.complete,
                "steps": len(path.step_times),
                "shots": shots,
                "track_step_s": min(steps),
                "fresh_search_s": min(fresh),
                "ratio": min(steps) / min(fresh),
                "fresh_other_class": other,
            }
        )
    return {"title": "track step vs fresh search (+ class label) at each parameter value, warm, best of repeats", "rows": rows}


def main() -> int:
    """Print the table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    report = bench(args.repeats)
    if args.json:
        json.dump(report, sys.stdout)
        print()
        return 0
    print(report["title"])
    head = f"{'case':<24} {'class':>5} {'steps':>5} {'shots':>6} {'track step [ms]':>16} {'fresh search [ms]':>18} {'ratio':>6}"
    print(head + "  fresh search on another class")
    for r in report["rows"]:
        print(
            f"{r['case']:<24} {r['class']:>5} {r['steps']:>5} {r['shots']:>6} {r['track_step_s'] * 1e3:>16.1f} "
            f"{r['fresh_search_s'] * 1e3:>18.1f} {r['ratio']:>6.1f}  {r['fresh_other_class']} of {r['steps']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
