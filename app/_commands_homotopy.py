"""CLI commands of the homotopy classes: catalog, lift, continue."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from redundancy_lab.core import (
    CATALOG_SAMPLES,
    CORRECTOR_TOLERANCE,
    METHODS,
    ROOT_TOLERANCE,
    Catalog,
    CatalogND,
    Continuation,
    Lift,
    LiftEnd,
    Problem,
    RedundancyError,
    catalog,
    continue_class,
    cost_unit,
    fiber_coordinate,
    lift,
    start_configuration,
)

from ._arguments import (
    add_problem_arguments,
    angles,
    bounded,
    check,
    count,
    number,
    problem_from_args,
    project_start,
    with_task,
)
from ._exit import EXIT_OK, EXIT_SEARCH_FAILED
from ._limits import CATALOG_SAMPLES as CATALOG_SAMPLES_LIMIT
from ._limits import CONTINUATION_POINTS, CONTINUATION_STEPS, CONTINUATION_TURNS, HOMOTOPY_CLASS, ITERATIONS, LIFT_STEPS, MU
from ._output import Progress, dump_json, key_values, table
from ._records import solution_record
from ._redundancy import report_catalog_nd


def register(sub: argparse._SubParsersAction) -> None:
    """Add this module's subcommands."""
    p = sub.add_parser(
        "catalog",
        help="every periodic solution in a μ range, with its homotopy class",
        description="Find ALL μ in [−M_m, M_m] (or the given range) with θ(t₁) = θ(t₀), label each with its homotopy "
        "class (winding number around the stretched configuration in the θ₃–θ₂ plane, counter-clockwise positive) "
        "and list the points where the paper's iteration (eq. 22) gets stuck (Zᵀe = 0, e ≠ 0).",
    )
    add_problem_arguments(p)
    p.add_argument("--mu-min", type=bounded(MU), default=None, help="left end of the range (default −M_m)")
    p.add_argument("--mu-max", type=bounded(MU), default=None, help="right end of the range (default +M_m)")
    p.add_argument(
        "--samples",
        type=count(CATALOG_SAMPLES_LIMIT),
        default=CATALOG_SAMPLES,
        help=f"initial μ samples, bisected where needed, {CATALOG_SAMPLES_LIMIT.low:g} to {CATALOG_SAMPLES_LIMIT.high:g} "
        f"(default {CATALOG_SAMPLES})",
    )
    p.add_argument(
        "--tol",
        type=number,
        default=ROOT_TOLERANCE,
        help=f"E every solution reaches, error bar included (default {ROOT_TOLERANCE:g}; the integrator is tightened for it)",
    )
    p.set_defaults(handler=run_catalog)

    p = sub.add_parser(
        "lift",
        help="reuse μ₀ of one start configuration at another (the paper's Steps 1–2)",
        description="Search from --mu0 at the start given by --theta0/--theta1 (Step 1) and from the same μ₀ at the target "
        "start --to-theta0/--to-theta1 (Step 2); compare the homotopy classes, and continue the source solution "
        "along the start fiber to the target.",
    )
    add_problem_arguments(p)
    p.add_argument("--mu0", type=bounded(MU), required=True, metavar="X", help="the initial μ₀ used at both starts")
    p.add_argument("--to-theta0", type=angles, default=None, metavar="A,B,C", help="explicit target θ(t₀) in radians")
    p.add_argument("--to-theta1", type=angles, default=None, metavar="X", help="target θ₁; the last two joints by IK (--elbow)")
    p.add_argument("--method", choices=METHODS, default="paper", help="paper (eqs. 21–22, default) or newton")
    p.add_argument("--sigma", type=number, default=0.5, help="step factor σ of eq. (22) (default 0.5)")
    p.add_argument("--tol", type=number, default=1e-10, help="stop when E < tol (default 1e-10)")
    p.add_argument(
        "--max-iter",
        type=count(ITERATIONS),
        default=400,
        help=f"largest number of iterations, ≤ {ITERATIONS.high:g} (default 400)",
    )
    p.add_argument(
        "--steps",
        type=count(LIFT_STEPS),
        default=24,
        help=f"continuation steps from source to target, ≤ {LIFT_STEPS.high:g} (default 24; 0 skips)",
    )
    p.set_defaults(handler=run_lift)

    p = sub.add_parser(
        "continue",
        help="follow a homotopy class around the start fiber",
        description="Follow the periodic solution of one class as the start configuration runs round the start fiber "
        "(fiber coordinate s): μ_f(s), r(s) and the velocity mismatch ‖θ̇(t₁) − θ̇(t₀)‖(s).",
    )
    add_problem_arguments(p)
    seed = p.add_mutually_exclusive_group()
    seed.add_argument(
        "--class",
        dest="klass",
        type=count(HOMOTOPY_CLASS),
        default=None,
        metavar="K",
        help="follow the cheapest solution of class K",
    )
    seed.add_argument("--mu0", type=bounded(MU), default=None, metavar="X", help="follow the solution Gauss–Newton finds from μ₀")
    p.add_argument(
        "--steps",
        type=count(CONTINUATION_STEPS),
        default=72,
        help=f"steps per turn round the fiber, ≤ {CONTINUATION_STEPS.high:g} (default 72)",
    )
    p.add_argument(
        "--turns",
        type=bounded(CONTINUATION_TURNS),
        default=1.0,
        help=f"how far round the fiber, {CONTINUATION_TURNS.low:g} to {CONTINUATION_TURNS.high:g} "
        f"(default 1; negative: decreasing s; steps × |turns| ≤ {CONTINUATION_POINTS.high:g})",
    )
    p.add_argument(
        "--tol",
        type=number,
        default=CORRECTOR_TOLERANCE,
        help=f"E every point reaches (default {CORRECTOR_TOLERANCE:g}; raised to the integrator's noise floor where higher)",
    )
    p.set_defaults(handler=run_continue)


def _start_s(problem: Problem) -> float | None:
    try:
        return fiber_coordinate(problem.arm, problem.task, problem.theta0)
    except RedundancyError:
        return None


def catalog_record(problem: Problem, result: Catalog) -> dict[str, Any]:
    """The ``catalog`` JSON object (keys are only ever added)."""
    return {
        "solutions": [
            {
                **solution_record(s.solution),
                "paper_attracting": s.paper_attracting,
                "E_error": s.E_error,
                "r_error": s.r_error,
                "integrator_tol": s.integrator_tol,
            }
            for s in result.solutions
        ],
        "traps": [{"mu": t.mu, "E": t.E, "attracting": t.attracting} for t in result.traps],
        "gaps": [{"mu_min": g.mu_range[0], "mu_max": g.mu_range[1], "reason": g.reason} for g in result.gaps],
        "elapsed_s": result.elapsed_s,
        "mu_range": list(result.mu_range),
        "shots": result.shots,
        "class_reason": result.class_reason,
        "warnings": list(result.warnings),
        "theta0": problem.theta0.tolist(),
        "s0": _start_s(problem),
        "manipulability": problem.manipulability,
        "cost": problem.cost,
    }


def run_catalog(args: argparse.Namespace) -> int:
    """``redundancy-lab catalog``."""
    problem = problem_from_args(args)
    with Progress("catalog", enabled=not args.json) as bar:
        result = catalog(problem, mu_min=args.mu_min, mu_max=args.mu_max, samples=args.samples, tol=args.tol, progress=bar)
    if isinstance(result, CatalogND):  # n ≥ 4: the box search
        return report_catalog_nd(problem, result, as_json=args.json)
    status = EXIT_OK if result.solutions else EXIT_SEARCH_FAILED
    if args.json:
        dump_json(with_task(catalog_record(problem, result), problem))
        return status
    print(problem.describe())
    print(f"periodic solutions with μ in [{result.mu_range[0]:.6g}, {result.mu_range[1]:.6g}]:")
    print(
        table(
            ["μ_f", "class", "E [rad]", f"r [{cost_unit(problem.cost)}]", "‖θ̇(t₁) − θ̇(t₀)‖", "min σ(J)", "eq. 22 drawn in"],
            [
                (
                    float(s.solution.mu[0]),
                    s.solution.homotopy_class.value if s.solution.homotopy_class.value is not None else "—",
                    s.solution.E,
                    s.solution.r,
                    s.solution.velocity_mismatch,
                    s.solution.min_singular_value,
                    s.paper_attracting,
                )
                for s in result.solutions
            ],
            digits=9,
        )
    )
    if result.class_reason:
        print(f"\nno homotopy classes: {result.class_reason}")
    if result.traps:
        print("\ntraps of the paper's iteration (Zᵀe = 0 but e ≠ 0):")
        rows = [(t.mu, t.E, t.attracting) for t in result.traps]
        print(table(["μ", "E [rad]", "attracting"], rows[:LISTED], digits=9) + _more(len(rows), "traps"))
    if result.gaps:
        print("\nnot searched (solutions there may be missing):")
        rows = [(g.mu_range[0], g.mu_range[1], g.reason) for g in result.gaps]
        print(table(["μ from", "μ to", "reason"], rows[:LISTED]) + _more(len(rows), "gaps"))
    for w in result.warnings[:LISTED]:
        print(f"warning: {w}")
    if len(result.warnings) > LISTED:
        print(f"… and {len(result.warnings) - LISTED} more warnings (all of them in --json)")
    print(f"\n{len(result.solutions)} solutions, {len(result.traps)} traps; {result.shots} shots in {result.elapsed_s:.3f} s")
    return status


LISTED = 40
"""Rows of traps, gaps and warnings the text output of ``catalog`` prints (``--json`` has them all)."""


def _more(count: int, what: str) -> str:
    """The line under a table cut at :data:`LISTED` rows (empty when nothing was cut)."""
    return f"\n… and {count - LISTED} more {what} (all of them in --json)" if count > LISTED else ""


def _target(args: argparse.Namespace, problem: Problem) -> np.ndarray:
    if (args.to_theta0 is None) == (args.to_theta1 is None):
        raise RedundancyError("give the target start with exactly one of --to-theta0 or --to-theta1")
    if args.to_theta0 is not None:
        return project_start(problem.arm, problem.task, args.to_theta0, name="target θ(t₀)")
    head = np.asarray(args.to_theta1, dtype=float)
    check(head.size == problem.arm.n - 2, f"target θ₁ needs {problem.arm.n - 2} values, got {head.size}")
    return start_configuration(problem.arm, problem.task, head, elbow=args.elbow)


def _end_record(end: LiftEnd) -> dict[str, Any]:
    return {**solution_record(end.solution), "s": end.s, "status": end.status, "message": end.message}


def lift_record(result: Lift) -> dict[str, Any]:
    """The ``lift`` JSON object (keys are only ever added)."""
    cont = result.continued
    return {
        "mu0": result.mu0,
        "method": result.method,
        "source": _end_record(result.source),
        "target": _end_record(result.target),
        "agree": result.agree,
        "continued": None
        if cont is None
        else {
            "complete": cont.complete,
            "failure": cont.failure,
            "mu_f": float(cont.points[-1].solution.mu[0]),
            "s": cont.points[-1].s,
            "steps": len(cont.points) - 1,
        },
        "continued_agrees": result.continued_agrees,
    }


def run_lift(args: argparse.Namespace) -> int:
    """``redundancy-lab lift``."""
    problem = problem_from_args(args)
    target = _target(args, problem)
    result = lift(
        problem,
        args.mu0,
        target,
        method=args.method,
        sigma=args.sigma,
        tol=args.tol,
        max_iter=args.max_iter,
        continuation_steps=args.steps,
    )
    if args.json:
        dump_json(with_task(lift_record(result), problem))
    else:
        print(problem.describe())
        rows = []
        for name, end in (("source (Step 1)", result.source), ("target (Step 2)", result.target)):
            sol = end.solution
            hc = sol.homotopy_class
            rows.append(
                (name, sol.theta0.tolist(), end.s, float(sol.mu[0]), hc.value if hc.ok else "—", sol.E, sol.r, end.status)
            )
        print(f"μ₀ = {result.mu0:g}, method {result.method}")
        print(table(["start", "θ(t₀)", "s", "μ_f", "class", "E", "r", "status"], rows, digits=8))
        print()
        pairs: list[tuple[str, Any]] = [("same class", "—" if result.agree is None else result.agree)]
        if result.continued is not None:
            c = result.continued
            pairs.append(
                (
                    "continued along the fiber to the target",
                    f"μ_f = {c.points[-1].solution.mu[0]:.9g}" if c.complete else f"failed: {c.failure}",
                )
            )
            agrees = "—" if result.continued_agrees is None else result.continued_agrees
            pairs.append(("continuation ends on the target's solution", agrees))
        for end in (result.source, result.target):
            if end.solution.homotopy_class.reason:
                pairs.append(("no class", end.solution.homotopy_class.reason))
        print(key_values(pairs))
    converged = result.source.status == "converged" and result.target.status == "converged"
    return EXIT_OK if converged else EXIT_SEARCH_FAILED


def continue_record(problem: Problem, result: Continuation) -> dict[str, Any]:
    """The ``continue`` JSON object (keys are only ever added)."""
    times = result.step_times
    return {
        "homotopy_class": result.homotopy_class,
        "complete": result.complete,
        "closes": result.closes,
        "failure": result.failure,
        "s_range": list(result.s_range),
        "points": [
            {
                **solution_record(p.solution),
                "s": p.s,
                "mismatch_along_fiber": p.mismatch_along_fiber,
                "dr_ds": p.dr_ds,
                "accepted_E": p.accepted_E,
            }
            for p in result.points
        ],
        "periodic_velocity_s": result.periodic_velocity_points().tolist(),
        "folds": [{"s": s, "mu_f": mu} for s, mu in result.folds],
        "winding": result.winding,
        "step_time_mean_s": float(times.mean()) if times.size else None,
        "step_time_max_s": float(times.max()) if times.size else None,
        "elapsed_s": result.elapsed_s,
        "shots": result.shots,
        "cost": problem.cost,
    }


def run_continue(args: argparse.Namespace) -> int:
    """``redundancy-lab continue``."""
    points = CONTINUATION_POINTS.problem(round(args.steps * abs(args.turns)))
    check(points is None, f"--steps × |--turns| (the points computed) {points}")
    problem = problem_from_args(args)
    if args.klass is None and args.mu0 is None:
        raise RedundancyError("give the solution to follow with --class K or --mu0 X")
    with Progress("continue", enabled=not args.json) as bar:
        result = continue_class(
            problem, mu0=args.mu0, klass=args.klass, steps=args.steps, turns=args.turns, tol=args.tol, progress=bar
        )
    if args.json:
        dump_json(with_task(continue_record(problem, result), problem))
        return EXIT_OK if result.complete else EXIT_SEARCH_FAILED
    print(problem.describe())
    stride = max(1, len(result.points) // 36)
    shown = list(range(0, len(result.points), stride))
    if shown[-1] != len(result.points) - 1:
        shown.append(len(result.points) - 1)
    rows = []
    for p in (result.points[i] for i in shown):
        sol = p.solution
        rows.append((p.s, float(sol.mu[0]), sol.homotopy_class.value, sol.E, sol.r, sol.velocity_mismatch, p.dr_ds))
    print(
        table(
            ["s", "μ_f", "class", "E", f"r [{cost_unit(problem.cost)}]", "‖θ̇(t₁) − θ̇(t₀)‖", "dr/ds"],
            rows,
            digits=8,
        )
    )
    zeros = result.periodic_velocity_points()
    times = result.step_times
    pairs: list[tuple[str, Any]] = [
        ("class followed", result.homotopy_class if result.homotopy_class is not None else "—"),
        ("went all the way", result.complete),
        ("μ_f returns after the turn", "—" if result.closes is None else result.closes),
        ("θ̇(t₁) = θ̇(t₀) too (r stationary) near s", zeros.tolist() if zeros.size else "nowhere on the path"),
        ("folds passed (s, μ_f)", [(round(s, 6), round(mu, 6)) for s, mu in result.folds] or "none"),
        ("turns round the fiber when closed", "—" if result.winding is None else result.winding),
        ("steps / mean step time [s]", f"{len(result.points) - 1} / {times.mean():.4f}" if times.size else "0"),
    ]
    if result.failure:
        pairs.append(("stopped", result.failure))
    print()
    print(key_values(pairs, digits=6))
    return EXIT_OK if result.complete else EXIT_SEARCH_FAILED
