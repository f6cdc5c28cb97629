"""CLI commands of the periodic features: local (eq. 18 versus the global solution), optimize-start."""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from redundancy_lab.core import (
    GRADIENTS,
    SCAN_STEPS,
    FiberPoint,
    LimitCycle,
    LocalVersusGlobal,
    PeriodicOptimum,
    PeriodicSetND,
    Problem,
    RedundancyError,
    catalog,
    compare,
    local_limit_cycle,
    optimize_classes,
    optimize_start,
    periodic_solutions_nd,
    wrap_angle,
)

from ._arguments import add_problem_arguments, angles, bounded, count, mus, problem_from_args, with_task
from ._limits import CYCLES, GAIN, HOMOTOPY_CLASS, OPTIMUM_STEPS, PERIODIC_SEEDS
from ._output import Progress, dump_json, key_values, table
from ._records import solution_record


def register(sub: argparse._SubParsersAction) -> None:
    """Add this module's subcommands."""
    p = sub.add_parser(
        "local",
        help="the local scheme of eq. (18) for K cycles beside the global solution",
        description="Run the resolved-rate scheme θ̇ = J⁺ẋ − α(I − J⁺J)∇H(θ) (eq. 18) for K cycles from θ(t₀) "
        "and report the drift ‖θ(k t₁) − θ(t₀)‖ and the cost of every cycle, beside the global "
        "(Euler–Lagrange, periodic) solution from the same θ(t₀).",
    )
    add_problem_arguments(p)
    p.add_argument(
        "--cycles",
        type=count(CYCLES),
        default=10,
        metavar="K",
        help=f"number of cycles K, {CYCLES.low:g} to {CYCLES.high:g} (default 10)",
    )
    p.add_argument(
        "--gradient",
        choices=GRADIENTS,
        default="none",
        help="criterion H: none (y = 0, pseudoinverse), manipulability (raise √det JJᵀ), "
        "home (H = ½‖θ − θ_home‖²) or potential (H = ρg, the cost's potential term) (default none)",
    )
    p.add_argument(
        "--gain",
        type=bounded(GAIN),
        default=1.0,
        metavar="ALPHA",
        help=f"gain α of eq. (18), {GAIN.low:g} to {GAIN.high:g} (default 1)",
    )
    p.add_argument("--home", type=angles, default=None, metavar="A,B,C", help="θ_home of --gradient home (default θ(t₀))")
    p.add_argument("--mu0", type=mus, default=None, metavar="MU", help="μ₀ of the global solution's search (default 0)")
    p.set_defaults(handler=run_local)

    p = sub.add_parser(
        "optimize-start",
        help="the fully periodic optimum of a class: r minimised over the start fiber",
        description="Follow the periodic solution of homotopy class K around the start fiber f⁻¹(x(t₀)) "
        "(continuation in the fiber coordinate s), minimise r(s), and check that there θ̇(t₁) = θ̇(t₀) too "
        "and that the solution repeats over 5 periods. The given θ(t₀) is where the continuation starts. "
        "With 4 or more links (no classes, an (n−2)-dimensional fiber) it lists the periodic solutions "
        "(θ and θ̇) the direct solve reaches from every catalog solution, cheapest first.",
    )
    add_problem_arguments(p)
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--class",
        dest="klass",
        type=count(HOMOTOPY_CLASS),
        default=0,
        metavar="K",
        help="homotopy class K (winding number, default 0)",
    )
    which.add_argument(
        "--all-classes",
        action="store_true",
        help="every class the catalog lists at the given start, from one joint scan of the fiber "
        '(--json: {"classes": [one optimize-start object per class], "elapsed_s": …})',
    )
    p.add_argument(
        "--steps",
        type=count(OPTIMUM_STEPS),
        default=SCAN_STEPS,
        metavar="N",
        help=f"continuation steps once around the fiber, {OPTIMUM_STEPS.low:g} to {OPTIMUM_STEPS.high:g} (default {SCAN_STEPS})",
    )
    p.add_argument(
        "--seeds",
        type=count(PERIODIC_SEEDS),
        default=None,
        metavar="N",
        help=f"with 4 or more links: start the direct periodic solve from the N cheapest catalog solutions, "
        f"{PERIODIC_SEEDS.low:g} to {PERIODIC_SEEDS.high:g} (default {DEFAULT_SEEDS})",
    )
    p.set_defaults(handler=run_optimize_start)


def limit_cycle_record(cycle: LimitCycle | str) -> dict[str, Any]:
    """The ``limit_cycle`` JSON object: the found cycle, or ``found: false`` and the reason."""
    if isinstance(cycle, str):
        return {"found": False, "message": cycle}
    return {
        "found": True,
        "message": None,
        "theta0": cycle.theta0.tolist(),
        "s": cycle.s,
        "r": cycle.r,
        "cost_velocity": cycle.cost_velocity,
        "cost_kinetic": cycle.cost_kinetic,
        "multipliers": cycle.multipliers.real.tolist(),
        "multipliers_imag": cycle.multipliers.imag.tolist(),
        "stable": cycle.stable,
        "settle_cycles": cycle.settle_cycles,
        "closure": cycle.closure,
        "tip_error": cycle.tip_error,
        "cycles_integrated": cycle.cycles_integrated,
        "newton_iterations": cycle.newton_iterations,
        "method": cycle.method,
        "elapsed_s": cycle.elapsed_s,
    }


def local_record(comparison: LocalVersusGlobal, cost: str, cycle: LimitCycle | str | None = None) -> dict[str, Any]:
    """The ``local`` JSON object (with ``limit_cycle`` when ``cycle`` is given: a :class:`LimitCycle` or why none)."""
    run, glob = comparison.local, comparison.global_
    extra = {} if cycle is None else {"limit_cycle": limit_cycle_record(cycle)}
    return {
        "cycles": [
            {
                "k": c.k,
                "drift": c.drift,
                "cost_velocity": c.cost_velocity,
                "cost_kinetic": c.cost_kinetic,
                "tip_error": c.tip_error,
                "min_manipulability": c.min_manipulability,
                "theta": c.theta.tolist(),
            }
            for c in run.cycles
        ],
        "global": {
            "mu_f": glob.mu_f.tolist(),
            "r": glob.r,
            "E": glob.E,
            "cost": cost,
            "cost_velocity": glob.cost_velocity,
            "cost_kinetic": glob.cost_kinetic,
            "velocity_mismatch": glob.velocity_mismatch,
            "drift": glob.drift.tolist(),
            "drift_fixed_mu": glob.drift_fixed_mu.tolist(),
            "drift_continued": glob.drift_continued.tolist(),
            "search_status": glob.search_status,
        },
        "theta0": run.theta0.tolist(),
        "n_cycles": len(run.cycles),
        "gradient": run.gradient,
        "gain": run.gain,
        "home": None if run.home is None else run.home.tolist(),
        "cost": cost,
        "weighted": run.weighted,
        "rtol": run.rtol,
        "elapsed_s": run.elapsed_s,
        **extra,
    }


def run_local(args: argparse.Namespace) -> int:
    """``redundancy-lab local``."""
    problem = problem_from_args(args)
    mu0 = np.zeros(problem.n_mu) if args.mu0 is None else problem.mu_vector(args.mu0)
    with Progress("local", enabled=not args.json) as bar:
        comparison = compare(problem, args.cycles, gradient=args.gradient, gain=args.gain, home=args.home, mu0=mu0, progress=bar)
        cycle: LimitCycle | str
        try:
            cycle = local_limit_cycle(problem, gradient=args.gradient, gain=args.gain, home=args.home)
        except RedundancyError as exc:
            cycle = str(exc)
    record = local_record(comparison, problem.cost, cycle)
    if args.json:
        dump_json(with_task(record, problem))
        return 0
    run, glob = comparison.local, comparison.global_
    print(problem.describe())
    inverse = "J_M⁺ = M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹" if run.weighted else "J⁺"
    label = f"y = 0 ({inverse})" if run.gradient == "none" else f"{inverse}, y = ∇H ({run.gradient}), α = {run.gain:g}"
    print(f"local scheme eq. (18), {label}; global solution μ_f = {glob.mu_f.tolist()} ({glob.search_status})\n")
    rows = [
        (c.k, c.drift, c.cost_velocity, c.cost_kinetic, glob.drift[i], glob.drift_continued[i]) for i, c in enumerate(run.cycles)
    ]
    print(
        table(
            ["k", "local drift [rad]", "local ∫½‖θ̇‖²", "local ∫½θ̇ᵀMθ̇", "global drift [rad]", "global, not restarted"],
            rows,
        )
    )
    print()
    print(
        key_values(
            [
                ("global ∫½‖θ̇‖² per cycle", glob.cost_velocity),
                ("global ∫½θ̇ᵀMθ̇ per cycle", glob.cost_kinetic),
                ("global ‖θ̇(t₁) − θ̇(t₀)‖  [rad/s]", glob.velocity_mismatch),
                ("largest tip error of eq. (18)", max(c.tip_error for c in run.cycles)),
                ("integration of eq. (18)", f"{run.elapsed_s:.2f} s (DOP853, rtol = atol = {run.rtol:g})"),
            ]
        )
    )
    print()
    if isinstance(cycle, str):
        print(f"limit cycle of eq. (18): none found: {cycle}")
    else:
        lam = ", ".join(f"{v.real:.6g}" if abs(v.imag) < 1e-12 else f"{v.real:.6g}{v.imag:+.6g}i" for v in cycle.multipliers)
        settle = "never (unstable)" if not cycle.stable else f"{cycle.settle_cycles:.3g} cycles per e-fold"
        print("limit cycle of eq. (18) (fixed point of the return map on the start fiber, by Newton):")
        print(
            key_values(
                [
                    ("θ(t₀) of the cycle  [rad]", cycle.theta0.tolist()),
                    *([("fiber coordinate s", cycle.s)] if cycle.s is not None else []),
                    (f"r per cycle ({problem.cost})", cycle.r),
                    ("multipliers λ", lam),
                    ("settles", settle),
                    ("‖θ(t₁) − θ(t₀)‖ on the cycle", cycle.closure),
                    ("found in", f"{cycle.elapsed_s:.2f} s ({cycle.cycles_integrated} cycles integrated, {cycle.method})"),
                ]
            )
        )
    print(
        "\nglobal drift: μ re-searched at each cycle's start; 'not restarted' integrates eq. "
        f"({'10' if problem.kinetic else '11'}) on through the cycles, which leaves the cycle because θ̇(t₁) ≠ θ̇(t₀)."
    )
    return 0


def _point_record(point: FiberPoint) -> dict[str, Any]:
    return {
        **solution_record(point.solution, mu_as_list=True),
        "s": point.s,
        "mismatch_along_z": point.mismatch_along_z,
        "dr_ds": point.dr_ds,
        "E_error": point.E_error,
        "velocity_error": point.velocity_error,
        "r_error": point.r_error,
        "integrator_tol": point.integrator_tol,
    }


def optimum_record(result: PeriodicOptimum, cost: str) -> dict[str, Any]:
    """The ``optimize-start`` JSON object."""
    best = result.optimum
    star = best.point
    scan = result.continuation
    return {
        **solution_record(star.solution, mu_as_list=True),
        "closure_error_5": result.closure_error_5,
        "closure_errors": result.closure_errors.tolist(),
        "velocity_closure_errors": result.velocity_closure_errors.tolist(),
        "s": star.s,
        "s_brent": best.s_brent,
        "s_from_mismatch": best.s_from_mismatch,
        "curvature": best.curvature,
        "theta_dot0": star.theta_dot0.tolist(),
        "homotopy_class": result.homotopy_class.value,
        "class_reason": result.homotopy_class.reason,
        "r_of_solution_at_given_start": result.given.solution.r,
        "given": _point_record(result.given),
        "minima": [
            {**_point_record(m.point), "s_from_mismatch": m.s_from_mismatch, "curvature": m.curvature} for m in result.minima
        ],
        "scan": {
            "s": [-float(wrap_angle(-p.s)) for p in scan.points],  # into (−π, π]
            "r": [p.solution.r for p in scan.points],
            "mu_f": [float(p.solution.mu[0]) for p in scan.points],
            "velocity_mismatch": [p.solution.velocity_mismatch for p in scan.points],
            "mismatch_along_fiber": [p.mismatch_along_fiber for p in scan.points],
            "dr_ds": [p.dr_ds for p in scan.points],
            "homotopy_class": [p.solution.homotopy_class.value for p in scan.points],
            "folds": [{"s": -float(wrap_angle(-s)), "mu_f": mu} for s, mu in scan.folds],
        },
        "continuation_closes": scan.closes,
        "continuation_failures": [] if scan.failure is None else [scan.failure],
        "shots": scan.shots,
        "cost": cost,
        "elapsed_s": result.elapsed_s,
        "E_error": star.E_error,
        "velocity_error": star.velocity_error,
        "r_error": star.r_error,
        "integrator_tol": star.integrator_tol,
        "floquet_multipliers_abs": np.abs(result.multipliers).tolist(),
        "closure_floor": result.closure_floor,
        "notes": list(result.notes),
    }


def run_optimize_start(args: argparse.Namespace) -> int:
    """``redundancy-lab optimize-start``."""
    problem = problem_from_args(args)
    if problem.arm.n >= 4:
        return _run_links(args, problem)
    if args.seeds is not None:
        raise RedundancyError("--seeds is for 4 or more links (with 3, each class's minima come from its scan round the fiber)")
    if getattr(args, "all_classes", False):
        return _run_all_classes(args, problem)
    with Progress("optimize-start", enabled=not args.json) as bar:
        result = optimize_start(problem, args.klass, steps=args.steps, progress=bar)
    if args.json:
        dump_json(with_task(optimum_record(result, problem.cost), problem))
        return 0
    best = result.optimum
    star = best.point
    print(problem.describe())
    print(f"homotopy class {args.klass} followed around the start fiber ({len(result.continuation.points)} starts)\n")
    print(
        key_values(
            [
                ("fiber coordinate s*", star.s),
                ("θ₀*  [rad]", star.solution.theta0.tolist()),
                ("μ_f", star.solution.mu.tolist()),
                ("r at θ₀*", star.solution.r),
                ("r at the given θ(t₀)", result.given.solution.r),
                ("‖θ̇(t₁) − θ̇(t₀)‖ at θ₀*  [rad/s]", star.solution.velocity_mismatch),
                ("‖θ̇(t₁) − θ̇(t₀)‖ at the given θ(t₀)", result.given.solution.velocity_mismatch),
                ("s where the mismatch is zero", best.s_from_mismatch),
                ("d²r/ds² at s*", best.curvature),
                ("homotopy class at θ₀*", klass.value if (klass := result.homotopy_class).ok else klass.reason),
                ("‖θ(5t₁) − θ₀*‖  [rad]", result.closure_error_5),
                ("estimated error of E, r", [star.E_error, star.r_error]),
                ("integrator rtol = atol", star.integrator_tol),
                ("largest Floquet multiplier |λ|", float(np.abs(result.multipliers[0]))),
            ]
        )
    )
    print("\nperiodicity, integrating on from (θ₀*, θ̇₀*):")
    print(
        table(
            ["k", "‖θ(k t₁) − θ₀*‖", "‖θ̇(k t₁) − θ̇₀*‖"],
            [(k + 1, e, v) for k, (e, v) in enumerate(zip(result.closure_errors, result.velocity_closure_errors, strict=True))],
        )
    )
    if len(result.minima) > 1:
        print("\nlocal minima of r(s) in the class:")
        print(
            table(
                ["s", "r", "μ_f", "‖θ̇(t₁) − θ̇(t₀)‖", "θ(t₀)"],
                [
                    (
                        m.point.s,
                        m.point.solution.r,
                        m.point.solution.mu[0],
                        m.point.solution.velocity_mismatch,
                        m.point.solution.theta0,
                    )
                    for m in result.minima
                ],
                digits=10,
            )
        )
    if result.continuation.failure is not None:
        print(f"note: {result.continuation.failure}")
        if star.solution.r > result.given.solution.r:
            print(
                "note: r at θ₀* is above r at the given θ(t₀): the scan, which begins there, stopped before coming back "
                "round to it, so the class's cheapest start may lie on the unscanned side of the given start"
            )
    print(f"\n{result.continuation.shots} shots in the continuation; {result.elapsed_s:.2f} s")
    return 0


DEFAULT_SEEDS = 8
"""Catalog solutions (the cheapest) optimize-start starts the n-link periodic solve from by default."""


def periodic_nd_record(found: PeriodicSetND, given_r: float | None) -> dict[str, Any]:
    """The ``optimize-start --json`` object for n ≥ 4: the cheapest solution's keys, then every one found."""
    rows = [
        {
            **solution_record(s.solution, mu_as_list=True),
            "E_error": s.E_error,
            "velocity_error": s.velocity_error,
            "r_error": s.r_error,
            "integrator_tol": s.problem.integrator_tol,
            "iterations": s.iterations,
        }
        for s in found.solves
    ]
    return {
        **(rows[0] if rows else {}),
        "periodic": rows,
        "r_cheapest_at_given_start": given_r,
        "seeds": found.seeds,
        "catalogued": found.catalogued,
        "duplicates": found.duplicates,
        "failed": [{"seed_mu": mu.tolist(), "reason": why} for mu, why in found.failed],
        "elapsed_s": found.elapsed_s,
    }


def _run_links(args: argparse.Namespace, problem: Problem) -> int:
    """``optimize-start`` with n ≥ 4 links: the periodic solutions reached from every catalog solution."""
    if args.all_classes or args.klass != 0:
        raise RedundancyError(
            f"homotopy classes are defined for 3 links; with {problem.arm.n} links optimize-start lists the periodic "
            "solutions the direct solve reaches from the catalog (leave out --class and --all-classes)"
        )
    listing = catalog(problem)
    found = periodic_solutions_nd(problem, listing=listing, seeds=args.seeds or DEFAULT_SEEDS)
    given = listing.solutions[0].solution.r if listing.solutions else None
    if args.json:
        dump_json(with_task(periodic_nd_record(found, given), problem))
        return 0
    print(problem.describe())
    print(
        f"the direct periodic solve (θ₀ free on the start fiber, μ ∈ R^{problem.arm.n - 2}) from each of the "
        f"{found.seeds} cheapest of the catalog's {found.catalogued} solutions at the given start\n"
    )
    if found.solves:
        print(
            table(
                ["rank", "r", "E", "‖θ̇(t₁) − θ̇(t₀)‖", "θ₀*  [rad]", "μ*"],
                [
                    (
                        i + 1,
                        s.solution.r,
                        s.solution.E,
                        s.solution.velocity_mismatch,
                        ", ".join(f"{v:.6f}" for v in s.solution.theta0),
                        ", ".join(f"{v:.6f}" for v in s.solution.mu),
                    )
                    for i, s in enumerate(found.solves)
                ],
                digits=10,
            )
        )
    else:
        print("no periodic solution reached")
    if given is not None:
        print(f"\nthe catalog's cheapest at the given start (θ̇ not periodic): r = {given:.10g}")
    print(
        f"{len(found.solves)} distinct, {found.duplicates} reached again, {len(found.failed)} seeds reached none; "
        f"{found.elapsed_s:.2f} s"
    )
    for mu, why in found.failed[:5]:
        print(f"  from μ = ({', '.join(f'{v:.6g}' for v in mu)}): {why}")
    if len(found.failed) > 5:
        print(f"  … and {len(found.failed) - 5} more (all of them in --json)")
    return 0


def _run_all_classes(args: argparse.Namespace, problem: Problem) -> int:
    """``optimize-start --all-classes``: every class's optimum from one joint scan (:func:`optimize_classes`)."""
    tic = time.perf_counter()
    with Progress("optimize-start", enabled=not args.json) as bar:
        every = optimize_classes(problem, steps=args.steps, progress=bar)
    elapsed = time.perf_counter() - tic
    failed = [{"homotopy_class": k, "reason": why} for k, why in every.failed.items()]
    status = 0 if len(every) else 1
    if args.json:
        classes = [with_task(optimum_record(result, problem.cost), problem) for result in every.values()]
        dump_json({"classes": classes, "failed": failed, "elapsed_s": elapsed})
        return status
    print(problem.describe())
    print("every homotopy class at the given start, followed together around the start fiber\n")
    print(
        table(
            ["K", "s*", "r*", "r at the given θ(t₀)", "‖θ̇(t₁) − θ̇(t₀)‖ at θ₀*", "‖θ(5t₁) − θ₀*‖", "minima"],
            [
                (
                    k,
                    result.optimum.point.s,
                    result.optimum.point.solution.r,
                    result.given.solution.r,
                    result.optimum.point.solution.velocity_mismatch,
                    result.closure_error_5,
                    len(result.minima),
                )
                for k, result in every.items()
            ],
            digits=10,
        )
    )
    for k, result in every.items():
        if result.continuation.failure is not None:
            print(f"note (class {k}): {result.continuation.failure}")
    for k, why in every.failed.items():
        print(f"class {k}: no optimum: {why}")
    print(f"\n{len(every)} classes in {elapsed:.2f} s" + (f" ({len(every.failed)} without an optimum)" if every.failed else ""))
    return status
