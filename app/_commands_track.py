"""CLI command track: follow one periodic solution while a task or arm parameter moves."""

from __future__ import annotations

import argparse
from typing import Any

from redundancy_lab.core import (
    METHODS,
    TRACK_AT_FOLD,
    TRACK_PARAMS,
    TRACK_TOLERANCE,
    Problem,
    RedundancyError,
    Track,
    cost_unit,
    start_on_fiber,
    track,
)

from ._arguments import add_problem_arguments, bounded, count, problem_from_args, with_task
from ._limits import ANGLE, COORDINATE, MU, TRACK_STEPS
from ._output import Progress, dump_json, fmt, table
from ._records import solution_record


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``track`` subcommand."""
    p = sub.add_parser(
        "track",
        help="follow one periodic solution while R, C or a link length moves",
        description="Find the periodic solution a search from --mu0 finds (as `solve` does), then follow that same "
        "solution by pseudo-arclength continuation in (parameter, μ) while --param moves to --to, checking its "
        "homotopy class at every step. It never jumps to another solution: at a fold (where the branch turns back "
        "in the parameter) it reports the fold and stops or turns (--at-fold); if the branch cannot be followed it "
        "says where and why. The start keeps θ₁ and the elbow branch, or its fiber coordinate with --hold-s. "
        "Exit status 0 when --to is reached, 1 otherwise.",
    )
    add_problem_arguments(p)
    p.add_argument("--param", choices=TRACK_PARAMS, required=True, help="the parameter that moves")
    p.add_argument("--to", type=bounded(COORDINATE), required=True, metavar="VALUE", help="its final value")
    p.add_argument("--mu0", type=bounded(MU), default=0.0, metavar="X", help="initial μ₀ of the seed search (default 0)")
    p.add_argument("--method", choices=METHODS, default="paper", help="seed search: paper (eqs. 21–22, default) or newton")
    p.add_argument(
        "--hold-s",
        type=bounded(ANGLE),
        default=None,
        metavar="S",
        help="start at fiber coordinate S of the start fiber and keep it (instead of θ₁ and the elbow branch)",
    )
    p.add_argument(
        "--at-fold", choices=TRACK_AT_FOLD, default="stop", help="at a fold: stop (default) or turn onto the other branch"
    )
    p.add_argument(
        "--steps", type=count(TRACK_STEPS), default=20, help="nominal number of continuation steps (default 20; adaptive)"
    )
    p.set_defaults(handler=run_track)


def _problem(args: argparse.Namespace) -> Problem:
    if args.hold_s is None:
        return problem_from_args(args)
    if args.theta0 is not None or args.theta1 is not None:
        raise RedundancyError("give either --hold-s or --theta0/--theta1 for the start, not both")
    base = problem_from_args(args)  # validates the arm and task; its start is replaced
    return base.with_start(start_on_fiber(base.arm, base.task, args.hold_s))


def track_record(result: Track) -> dict[str, Any]:
    """The ``track`` JSON object (the CLI contract: keys are only ever added)."""
    return {
        "param": result.param,
        "from": result.start,
        "to": result.to,
        "hold": result.hold,
        "homotopy_class": result.homotopy_class,
        "complete": result.complete,
        "points": [
            {
                **solution_record(q.solution),
                "param": q.param,
                "slope": q.slope,
                "newton_iterations": q.newton_iterations,
            }
            for q in result.points
        ],
        "events": [{"kind": e.kind, "param": e.param, "mu": e.mu, "reason": e.reason} for e in result.events],
        "tolerance": TRACK_TOLERANCE,
        "shots": result.shots,
        "step_time_mean_s": float(result.step_times.mean()) if result.step_times.size else None,
        "elapsed_s": result.elapsed_s,
    }


def run_track(args: argparse.Namespace) -> int:
    """``redundancy-lab track``."""
    problem = _problem(args)
    hold = "theta1" if args.hold_s is None else "s"
    with Progress("track", enabled=not args.json) as bar:
        result = track(
            problem,
            args.param,
            args.to,
            mu0=args.mu0,
            hold=hold,
            method=args.method,
            at_fold=args.at_fold,
            steps=args.steps,
            progress=bar,
        )
    if args.json:
        dump_json(with_task(track_record(result), problem))
        return 0 if result.complete else 1
    print(problem.describe())
    held = "θ₁ and the elbow branch" if hold == "theta1" else "the fiber coordinate s"
    print(
        f"tracking the solution of class {result.homotopy_class} found from μ₀ = {args.mu0:g} as {args.param} goes "
        f"{result.start:g} → {result.to:g} (start held by {held}; every point E ≤ {TRACK_TOLERANCE:g})"
    )
    print(
        table(
            [args.param, "μ_f", f"r [{cost_unit(problem.cost)}]", "E [rad]", "class"],
            [
                (q.param, float(q.solution.mu[0]), q.solution.r, q.solution.E, q.solution.homotopy_class.value)
                for q in result.points
            ],
            digits=9,
        )
    )
    for e in result.events:
        print(f"{e.kind} at {args.param} = {fmt(e.param, 10)}: {e.reason}")
    mean = f"{result.step_times.mean() * 1e3:.1f} ms" if result.step_times.size else "—"
    status = f"reached {args.param} = {result.to:g}" if result.complete else f"did not reach {args.param} = {result.to:g}"
    folds = len(result.folds)
    if not result.complete and folds and result.points[-1].param == result.start:
        status += f": turned at {folds} fold{'s' if folds > 1 else ''} and came back to {args.param} = {result.start:g}"
        end, seed = result.points[-1].solution.mu[0], result.points[0].solution.mu[0]
        status += f" on another branch (μ_f = {end:.9g}, was {seed:.9g})"
    print(f"\n{status}; {len(result.points)} points, {result.shots} shots, mean step {mean}, {result.elapsed_s:.2f} s")
    return 0 if result.complete else 1
