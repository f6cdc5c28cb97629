"""Every class on random tasks: does each go once round its start fiber and close, and has each an optimum? (a script).

Draws random 3-link arms (links 1.5–3.2), tasks, starts (fiber coordinate s uniform) and costs (40 % kinetic energy);
for every class the catalog lists at the start, runs ``continue_class`` once round and then ``optimize_classes``
for all classes, and writes one JSON line per task: the task, its classes, and in ``bad`` each class whose
continuation did not complete and close (key K) or whose optimum failed or is not periodic (key "optK"), with the
reason. Tasks the fiber module refuses are written with ``refused``. The circle tasks cover C anywhere the start
fiber is one closed curve; ``--family any`` draws ellipses, figure-8s and Lissajous curves (1:2, 2:1, 3:2, 2:3),
a quarter of them rest-to-rest and a third clockwise. The same seed draws the same tasks.

Measured (this script's first runs): 544 circle tasks, 1771 classes, 3 continuations failed, all since fixed (each a
regression test in tests/test_folds.py); the non-circle tasks fail far more often, mostly Lissajous curves near the
workspace edge whose class branches turn with radii below the continuation's resolution (README, *Folds*).

Usage::

    python tests/benchmarks/survey_classes.py [--seed 11] [--tasks 100] [--family circle|any] [--out survey.jsonl]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from redundancy_lab.core import Arm, CircleTask, Problem, RedundancyError, Task, catalog, continue_class, optimize_classes
from redundancy_lab.core._fiber import start_on_fiber


def _circle(rng: np.random.Generator, links: tuple[float, ...]) -> tuple[Task, dict[str, Any]] | None:
    """A circle about (C, 0) whose every point has the simple start fiber (θ₁ bounded, the folded bound inactive)."""
    l1, l2, l3 = links
    lo = max(l2 + l3 - l1, l1 - l2 - l3, 0.0) + 0.05
    hi = l1 + l2 + l3 - 0.05
    folded = (l1 - abs(l2 - l3), l1 + abs(l2 - l3))
    radius = float(np.round(rng.uniform(0.3, 1.6), 2))
    if hi - radius <= lo + radius:
        return None
    center = float(np.round(rng.uniform(lo + radius, hi - radius), 2))
    if center - radius < folded[1] and center + radius > folded[0]:
        return None
    return CircleTask.create(radius, center), {"R": radius, "C": center}


def _other(rng: np.random.Generator, links: tuple[float, ...]) -> tuple[Task, dict[str, Any]]:
    """An ellipse, figure-8 or Lissajous curve about a centre at 55–85 % of the reach, any time law and direction."""
    d = float(rng.uniform(0.55, 0.85) * sum(links))
    angle = float(rng.uniform(-math.pi, math.pi))
    cx, cy = round(d * math.cos(angle), 2), round(d * math.sin(angle), 2)
    a, b = float(np.round(rng.uniform(0.3, 1.3), 2)), float(np.round(rng.uniform(0.3, 1.3), 2))
    family = str(rng.choice(["ellipse", "figure8", "lissajous"]))
    if family == "ellipse":
        spec = f"ellipse:{cx},{cy},{a},{b},{rng.uniform(0, 3):.2f},{rng.uniform(0, 6):.2f}"
    elif family == "figure8":
        spec = f"figure8:{cx},{cy},{a},{b}"
    else:
        p, q = [(1, 2), (2, 1), (3, 2), (2, 3)][int(rng.integers(4))]
        spec = f"lissajous:{cx},{cy},{a},{b},{p},{q},{rng.uniform(0, 1.5):.2f}"
    law = "rest-to-rest" if rng.random() < 0.25 else "constant"
    clockwise = bool(rng.random() < 0.3)
    return Task.from_spec(spec, time_law=law, clockwise=clockwise), {"spec": spec, "law": law, "clockwise": clockwise}


def survey_task(problem: Problem) -> dict[str, Any]:
    """The classes of ``problem``'s start and, in ``bad``, each class that does not go round and close or has no
    periodic optimum."""
    listing = catalog(problem)
    classes = [k for k in listing.classes if k is not None]
    bad: dict[str, str] = {}
    for k in classes:
        try:
            turn = continue_class(problem, klass=k, listing=listing)
        except RedundancyError as exc:  # the seed itself did not close
            bad[str(k)] = f"raised: {exc}"
            continue
        if not (turn.complete and turn.closes):
            bad[str(k)] = f"complete={turn.complete} closes={turn.closes}: {turn.failure}"
    optima = optimize_classes(problem, classes, listing=listing)
    for k in classes:
        if k in optima.failed:
            bad[f"opt{k}"] = optima.failed[k]
        elif not optima.optima[k].optimum.point.solution.velocity_mismatch < 1e-8:
            bad[f"opt{k}"] = f"velocity mismatch {optima.optima[k].optimum.point.solution.velocity_mismatch:.3g}"
    return {"classes": classes, "bad": bad}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--tasks", type=int, default=100, help="tasks to draw (circles outside the range are skipped)")
    parser.add_argument("--family", choices=("circle", "any"), default="circle")
    parser.add_argument("--out", type=Path, default=None, help="append the JSON lines here too")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    totals = {"tasks": 0, "classes": 0, "failed_classes": 0, "refused": 0}
    for _ in range(args.tasks):
        links = tuple(float(x) for x in np.round(rng.uniform(1.5, 3.2, 3), 2))
        drawn = _circle(rng, links) if args.family == "circle" else _other(rng, links)
        if drawn is None:
            continue
        task, described = drawn
        s0 = float(np.round(rng.uniform(-math.pi, math.pi), 3))
        cost = "kinetic" if rng.random() < 0.4 else "velocity"
        record: dict[str, Any] = {"links": links, **described, "s0": s0, "cost": cost}
        tic = time.perf_counter()
        try:
            arm = Arm.create(links)
            record.update(survey_task(Problem.create(arm, task, start_on_fiber(arm, task, s0), cost=cost)))
            totals["tasks"] += 1
            totals["classes"] += len(record["classes"])
            totals["failed_classes"] += len(record["bad"])
        except RedundancyError as exc:
            record["refused"] = str(exc)[:300]
            totals["refused"] += 1
        record["seconds"] = round(time.perf_counter() - tic, 1)
        line = json.dumps(record, ensure_ascii=False)
        print(line, flush=True)
        if args.out is not None:
            with args.out.open("a") as out:
                out.write(line + "\n")
    print(json.dumps({"totals": totals}), flush=True)


if __name__ == "__main__":
    main()
