"""CLI commands of the core solver: solve, sweep, reproduce, bench."""

from __future__ import annotations

import argparse
import csv
from typing import Any

import numpy as np

from redundancy_lab.core import (
    METHODS,
    Problem,
    RedundancyError,
    SearchResult,
    cost_parts,
    cost_rate,
    cost_unit,
    homotopy_class,
    search,
    sweep,
    trajectory,
)

from ._arguments import add_problem_arguments, bounded, count, mus, number, problem_from_args, with_task
from ._exit import EXIT_OK, EXIT_SEARCH_FAILED
from ._limits import ITERATIONS, MU, NAIVE_SAMPLES, SWEEP_SAMPLES
from ._output import Progress, dump_json, key_values, table
from ._redundancy import check_cheaper


def register(sub: argparse._SubParsersAction) -> None:
    """Add this module's subcommands."""
    p = sub.add_parser(
        "solve",
        help="search μ that closes the cycle (eqs. 21–22)",
        description="Search the null-space parameter μ of θ̇(t₀) = J⁺ẋ(t₀) − Zμ until θ(t₁) = θ(t₀).",
    )
    add_problem_arguments(p)
    p.add_argument("--mu0", type=mus, default=None, metavar="MU", help="initial μ₀ (default 0); for n > 3 links a comma list")
    p.add_argument("--sigma", type=number, default=0.5, help="step factor σ ∈ (0, 1) of eq. (22) (default 0.5)")
    p.add_argument("--tol", type=number, default=1e-8, help="stop when E = Σ|eᵢ| < tol (default 1e-8)")
    p.add_argument(
        "--max-iter",
        type=count(ITERATIONS),
        default=200,
        help=f"largest number of iterations, ≤ {ITERATIONS.high:g} (default 200)",
    )
    p.add_argument("--method", choices=METHODS, default="paper", help="paper (eqs. 21–22, default) or newton (Gauss–Newton)")
    p.add_argument(
        "--trajectory-csv",
        default=None,
        metavar="PATH",
        help="also write θᵢ(t), θ̇ᵢ(t) and p(t) with its two parts over one period of the solution found (CSV)",
    )
    p.add_argument(
        "--catalog",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="afterwards run the catalog and say if a cheaper periodic solution is known (default on; --no-catalog skips it)",
    )
    p.set_defaults(handler=run_solve)

    p = sub.add_parser(
        "sweep", help="E(μ) and r(μ) over [−M_m, M_m] (Fig. 2)", description="Shoot N equally spaced μ and report E(μ) and r(μ)."
    )
    add_problem_arguments(p)
    p.add_argument(
        "--samples",
        type=count(SWEEP_SAMPLES),
        default=401,
        help=f"number of μ samples N, {SWEEP_SAMPLES.low:g} to {SWEEP_SAMPLES.high:g} (default 401)",
    )
    p.add_argument("--mu-min", type=bounded(MU), default=None, help="left end of the range (default −M_m)")
    p.add_argument("--mu-max", type=bounded(MU), default=None, help="right end of the range (default +M_m)")
    p.set_defaults(handler=run_sweep)

    p = sub.add_parser(
        "reproduce",
        help="recompute every number the paper prints",
        description="Recompute the paper's numbers from the printed and the exact start configurations.",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(handler=run_reproduce)

    p = sub.add_parser(
        "bench",
        help="speed of the compiled shooter against the naive baseline",
        description="Time a 2001-sample sweep of Task 1 against one solve_ivp call per μ with np.linalg.pinv.",
    )
    p.add_argument(
        "--samples",
        type=count(SWEEP_SAMPLES),
        default=2001,
        help=f"samples of the timed sweep, {SWEEP_SAMPLES.low:g} to {SWEEP_SAMPLES.high:g} (default 2001)",
    )
    p.add_argument(
        "--naive-samples",
        type=count(NAIVE_SAMPLES),
        default=6,
        help=f"μ values timed with the naive baseline, {NAIVE_SAMPLES.low:g} to {NAIVE_SAMPLES.high:g} (default 6)",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(handler=run_bench)


def mu_start(problem: Problem, values: list[float] | None) -> np.ndarray:
    """μ₀ from a ``--mu0`` value (default 0)."""
    return np.zeros(problem.n_mu) if values is None else problem.mu_vector(values)


TRAJECTORY_SAMPLES = 401
"""Rows of ``solve --trajectory-csv`` (equally spaced over one period, ends included)."""


def cost_record(problem: Problem) -> dict[str, Any]:
    """The cost's description for ``--json`` (eq. 6): metric, W, ρ, potential, discs."""
    spec = problem.cost_spec
    return {
        "cost_description": spec.describe(),
        "weight": spec.weight.tolist(),
        "rho": spec.rho,
        "potential": spec.potential,
        "obstacles": spec.obstacles.tolist(),
        "obstacle_range": spec.obstacle_range,
    }


def cost_parts_record(problem: Problem, mu: np.ndarray, ok: bool) -> dict[str, Any]:
    """``r_motion`` = ∫½θ̇ᵀMθ̇ dt and ``r_potential`` = ∫ρg dt (Simpson on a dense trajectory), null if the shot failed."""
    if not ok:
        return {"r_motion": None, "r_potential": None}
    motion, potential = cost_parts(problem, mu)
    return {"r_motion": motion, "r_potential": potential}


def write_trajectory_csv(path: str, problem: Problem, mu: np.ndarray) -> None:
    """θᵢ(t), θ̇ᵢ(t), p(t), ½θ̇ᵀMθ̇ and ρg over one period into ``path`` (text fields quoted)."""
    t, theta, theta_dot, _ = trajectory(problem, mu, samples=TRAJECTORY_SAMPLES)
    n = problem.arm.n
    motion, potential = cost_rate(problem, theta, theta_dot)
    header = ["t", *(f"theta{i + 1}" for i in range(n)), *(f"theta_dot{i + 1}" for i in range(n)), "p", "p_motion", "p_potential"]
    try:
        with open(path, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh, quoting=csv.QUOTE_NONNUMERIC)
            writer.writerow(header)
            for i in range(len(t)):
                writer.writerow(
                    [
                        float(t[i]),
                        *map(float, theta[i]),
                        *map(float, theta_dot[i]),
                        float(motion[i] + potential[i]),
                        float(motion[i]),
                        float(potential[i]),
                    ]
                )
    except OSError as exc:
        raise RedundancyError(f"--trajectory-csv: cannot write {path!r}: {exc.strerror or exc}") from None


def solve_record(problem: Problem, result: SearchResult) -> dict[str, Any]:
    """The ``solve`` JSON object (the CLI contract: keys are only ever added)."""
    shot = result.shot
    label = homotopy_class(problem, shot)
    return {
        "mu_f": result.mu_f.tolist(),
        "E": shot.solution.E,
        "r": shot.solution.r,
        "iterations": result.iterations,
        "status": result.status,
        "converged": result.converged,
        "message": result.message,
        "shots": result.shots,
        "theta0": problem.theta0.tolist(),
        "theta_dot0": shot.theta_dot0.tolist(),
        "theta1": shot.theta1.tolist(),
        "e": shot.e.tolist(),
        "Z": problem.Z.tolist(),
        "manipulability": problem.manipulability,
        "velocity_mismatch": shot.solution.velocity_mismatch,
        "min_singular_value": shot.solution.min_singular_value,
        "cost": problem.cost,
        "homotopy_class": label.value,
        "homotopy_class_reason": label.reason,
        "history": [{"k": h.k, "mu": h.mu.tolist(), "H": h.H, "sigma": h.sigma, "E": h.E} for h in result.history],
        **cost_record(problem),
        **cost_parts_record(problem, shot.solution.mu, shot.solution.ok),
        "stall_kind": result.stall_kind,
    }


def run_solve(args: argparse.Namespace) -> int:
    """``redundancy-lab solve``."""
    problem = problem_from_args(args)
    mu0 = mu_start(problem, args.mu0)
    result = search(problem, mu0, sigma=args.sigma, tol=args.tol, max_iter=args.max_iter, method=args.method)
    record = solve_record(problem, result)
    status = EXIT_OK if result.converged else EXIT_SEARCH_FAILED
    if args.trajectory_csv is not None:
        if result.shot.solution.ok:
            write_trajectory_csv(args.trajectory_csv, problem, result.shot.solution.mu)
        else:
            raise RedundancyError(
                f"--trajectory-csv: the last shot failed ({result.shot.solution.reason}), no trajectory to write"
            )
    cheaper = check_cheaper(problem, result, enabled=args.catalog)
    record.update(cheaper.record)
    if args.json:
        dump_json(with_task(record, problem))
        return status
    print(problem.describe())
    print(
        key_values(
            [
                ("status", f"{result.status} ({result.message})"),
                ("μ_f", result.mu_f.tolist()),
                ("E = Σ|θ(t₁) − θ(t₀)|  [rad]", result.shot.solution.E),
                (f"r = ∫p dt  [{cost_unit(problem.cost)}]", result.shot.solution.r),
                *(
                    [("  ∫½θ̇ᵀMθ̇ dt / ∫ρg dt", f"{record['r_motion']:.10g} / {record['r_potential']:.10g}")]
                    if problem.cost_spec.has_potential and record["r_motion"] is not None
                    else []
                ),
                ("iterations / shots", f"{result.iterations} / {result.shots}"),
                (
                    "homotopy class",
                    record["homotopy_class"]
                    if record["homotopy_class"] is not None
                    else f"— ({record['homotopy_class_reason']})",
                ),
                ("θ̇(t₀)  [rad/s]", result.shot.theta_dot0.tolist()),
                ("‖θ̇(t₁) − θ̇(t₀)‖  [rad/s]", result.shot.solution.velocity_mismatch),
                ("min σ(J) along the way", result.shot.solution.min_singular_value),
                ("M_m", problem.manipulability),
                ("Z", problem.Z[:, 0].tolist() if problem.n_mu == 1 else problem.Z.tolist()),
            ]
        )
    )
    if cheaper.note:
        print(f"note: {cheaper.note}")
    return status


def run_sweep(args: argparse.Namespace) -> int:
    """``redundancy-lab sweep``."""
    problem = problem_from_args(args)
    with Progress("sweep", enabled=not args.json) as bar:
        result = sweep(problem, samples=args.samples, mu_min=args.mu_min, mu_max=args.mu_max, progress=bar)
    shots = result.shots
    failed = shots.failed
    if args.json:
        dump_json(
            {
                "mu": result.mu.tolist(),
                "E": shots.E.tolist(),
                "r": shots.r.tolist(),
                "failed": failed,
                "elapsed_s": result.elapsed_s,
                "mu_range": list(result.mu_range),
                "velocity_mismatch": shots.velocity_mismatch.tolist(),
                "min_singular_value": shots.min_singular_value.tolist(),
                "manipulability": problem.manipulability,
                "task": problem.task.to_json(),
            }
        )
        return 0
    print(problem.describe())
    stride = max(1, len(shots) // 40)
    rows = [(result.mu[i], shots.E[i], shots.r[i], failed[i] or "") for i in range(0, len(shots), stride)]
    print(table(["μ", "E [rad]", f"r [{cost_unit(problem.cost)}]", "failure"], rows))
    n_failed = sum(f is not None for f in failed)
    print(
        f"\n{len(shots)} samples on [{result.mu_range[0]:.6g}, {result.mu_range[1]:.6g}]"
        f"{f' (every {stride}th shown)' if stride > 1 else ''}; {n_failed} failed; "
        f"{result.elapsed_s * 1e3:.1f} ms of integration ({len(shots) / max(result.elapsed_s, 1e-12):,.0f} shots/s)"
    )
    return 0


def run_reproduce(args: argparse.Namespace) -> int:
    """``redundancy-lab reproduce``."""
    from ._reproduce import reproduce

    with Progress("reproduce", enabled=not args.json) as bar:
        report = reproduce(progress=bar)
    if args.json:
        dump_json(report)
        return 0
    print(report["title"])
    print(
        table(
            ["quantity", "printed", "from printed θ₀", "from exact θ₀", "exact − printed", "note"],
            [(r["what"], r["printed"], r["from_printed"], r["from_exact"], r["difference"], r["note"]) for r in report["rows"]],
        )
    )
    print("\nθ̇ periodicity (the paper says θ̇(t₁) = θ̇(t₀) follows once θ(t₁) = θ(t₀)):")
    print(
        table(
            ["solution", "μ_f", "E", "‖θ̇(t₁) − θ̇(t₀)‖ [rad/s]"],
            [(m["solution"], m["mu_f"], m["E"], m["velocity_mismatch"]) for m in report["velocity_mismatch"]],
        )
    )
    exc = report["joint_one_excursion"]
    print("\nJoint one moves much less in Fig. 6 than in solution A (the paper's remark), as max − min of θ₁:")
    print(
        table(
            ["solution", "μ_f", "min θ₁ [rad]", "max θ₁ [rad]", "excursion [rad]"],
            [(k, v["mu_f"], v["theta1_min"], v["theta1_max"], v["excursion"]) for k, v in exc.items() if isinstance(v, dict)],
        )
    )
    print(f"kinetic / A: {exc['ratio_kinetic_to_A']:.3f}")
    return 0


def run_bench(args: argparse.Namespace) -> int:
    """``redundancy-lab bench``."""
    from ._bench import bench

    with Progress("bench", enabled=not args.json) as bar:
        report = bench(samples=args.samples, naive_samples=args.naive_samples, progress=bar)
    if args.json:
        dump_json(report)
        return 0
    print(report["title"])
    print(
        table(
            ["path", "shots", "total [s]", "per shot [µs]", "shots/s"],
            [(r["path"], r["shots"], r["total_s"], r["per_shot_us"], round(r["shots_per_s"])) for r in report["rows"]],
            digits=4,
        )
    )
    print(f"\nspeed-up of the compiled sweep over the naive baseline: {report['ratio']:,.0f}× (goal ≥ 1000×)")
    for line in report.get("extra", []):
        print(line)
    return 0
