"""CLI commands of the periodic features: local (eq. 18 versus the global solution), optimize-start."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from core._errors import require
from core._local import GRADIENTS, LocalVersusGlobal, compare

from ._output import Progress, dump_json, key_values, table
from .cli import add_problem_arguments, number, numbers, problem_from_args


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
    p.add_argument("--cycles", type=int, default=10, metavar="K", help="number of cycles K (default 10)")
    p.add_argument(
        "--gradient",
        choices=GRADIENTS,
        default="none",
        help="criterion H: none (y = 0, pseudoinverse), manipulability (raise √det JJᵀ) "
        "or home (H = ½‖θ − θ_home‖²) (default none)",
    )
    p.add_argument("--gain", type=number, default=1.0, metavar="ALPHA", help="gain α ≥ 0 of eq. (18) (default 1)")
    p.add_argument("--home", type=numbers, default=None, metavar="A,B,C", help="θ_home of --gradient home (default θ(t₀))")
    p.add_argument("--mu0", type=numbers, default=None, metavar="MU", help="μ₀ of the global solution's search (default 0)")
    p.set_defaults(handler=run_local)


def local_record(comparison: LocalVersusGlobal, cost: str) -> dict[str, Any]:
    """The ``local`` JSON object."""
    run, glob = comparison.local, comparison.global_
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
        "rtol": run.rtol,
        "elapsed_s": run.elapsed_s,
    }


def run_local(args: argparse.Namespace) -> int:
    """``redundancy-lab local``."""
    require(args.cycles >= 1, f"--cycles must be at least 1, got {args.cycles}")
    problem = problem_from_args(args)
    mu0 = np.zeros(problem.n_mu) if args.mu0 is None else problem.mu_vector(args.mu0)
    with Progress("local", enabled=not args.json) as bar:
        comparison = compare(problem, args.cycles, gradient=args.gradient, gain=args.gain, home=args.home, mu0=mu0, progress=bar)
    record = local_record(comparison, problem.cost)
    if args.json:
        dump_json(record)
        return 0
    run, glob = comparison.local, comparison.global_
    print(problem.describe())
    label = "y = 0 (pseudoinverse)" if run.gradient == "none" else f"y = ∇H ({run.gradient}), α = {run.gain:g}"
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
    print(
        "\nglobal drift: μ re-searched at each cycle's start; 'not restarted' integrates eq. "
        f"({'10' if problem.kinetic else '11'}) on through the cycles, which leaves the cycle because θ̇(t₁) ≠ θ̇(t₀)."
    )
    return 0
