"""The ``redundancy-lab`` command line.

``redundancy-lab`` alone starts the dashboard; subcommands run the solver. Every
solver command takes the same task and start flags and ``--json``. Bad input is
reported in a line or two on stderr with exit status 2 (no traceback).
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Sequence

import numpy as np

from redundancy_lab.core import PAPER, Arm, CircleTask, Problem, RedundancyError, start_configuration
from redundancy_lab.core._arm import as_finite_vector

EXIT_BAD_INPUT = 2

Handler = Callable[[argparse.Namespace], int]

_NUMBER_LIST = re.compile(r"^-[\d.]*\d[\d.eE+\-]*(,[+\-]?[\d.eE+\-]*)*$|^-(nan|inf)", re.IGNORECASE)


def numbers(text: str) -> list[float]:
    """Parse '1,2.5,-3' into floats (argparse type)."""
    try:
        values = [float(v) for v in text.split(",") if v.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(f"cannot read {text!r} as comma-separated numbers") from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one number")
    return values


def number(text: str) -> float:
    """Parse one float (argparse type); NaN/inf are rejected later with a clear message."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"cannot read {text!r} as a number") from None


def add_problem_arguments(parser: argparse.ArgumentParser) -> None:
    """The task, arm, cost and start flags every solver command shares."""
    g = parser.add_argument_group("task and arm (defaults: the paper's Task 1)")
    g.add_argument(
        "--links", type=numbers, default=list(PAPER.lengths), metavar="L1,L2,...", help="link lengths (default 3,2.5,2)"
    )
    g.add_argument(
        "--masses", type=numbers, default=None, metavar="M1,M2,...", help="point masses at the link ends (default 1 each)"
    )
    g.add_argument("--radius", type=number, default=1.0, metavar="R", help="circle radius R (default 1)")
    g.add_argument("--center", type=number, default=6.0, metavar="C", help="circle centre (C, 0) (default 6)")
    g.add_argument("--cost", choices=("velocity", "kinetic"), default="velocity", help="p = ½‖θ̇‖² or ½θ̇ᵀMθ̇ (default velocity)")
    s = parser.add_argument_group("start configuration θ(t₀) (default: θ₁ = π/4, elbow up: solutions A/B)")
    s.add_argument("--theta0", type=numbers, default=None, metavar="A,B,C", help="explicit θ(t₀) in radians")
    s.add_argument("--theta1", type=numbers, default=None, metavar="X", help="θ₁ (θ₁..θₙ₋₂ for n > 3); the last two joints by IK")
    s.add_argument("--elbow", choices=("up", "down"), default="up", help="branch of the IK: up = θₙ < 0 (default, the paper's)")
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def problem_from_args(args: argparse.Namespace) -> Problem:
    """Build and validate the :class:`core.Problem` the flags describe."""
    arm = Arm.create(args.links, args.masses)
    task = CircleTask.create(args.radius, args.center)
    if args.theta0 is not None and args.theta1 is not None:
        raise RedundancyError("give either --theta0 or --theta1, not both")
    if args.theta0 is not None:
        theta0 = as_finite_vector(args.theta0, "θ(t₀)")
    else:
        if args.theta1 is None and arm.n != 3:
            raise RedundancyError(f"for {arm.n} links give --theta0 or --theta1 with {arm.n - 2} values")
        head = [PAPER.theta1_ab] if args.theta1 is None else args.theta1
        task.check_workspace(arm)  # before the IK, so an unreachable circle is what gets reported
        theta0 = start_configuration(arm, task, np.asarray(head), elbow=args.elbow)
    return Problem.create(arm, task, theta0, cost=args.cost)


def build_parser() -> argparse.ArgumentParser:
    """The full parser: dashboard flags plus one subparser per command."""
    from . import _commands_atlas, _commands_core, _commands_homotopy, _commands_periodic

    parser = argparse.ArgumentParser(
        prog="redundancy-lab",
        description="Globally optimal redundancy resolution of a planar arm on a cyclic circle task. "
        "Without a command, starts the dashboard.",
    )
    parser.add_argument("--host", default="127.0.0.1", help="dashboard host (default 127.0.0.1; 0.0.0.0 shares it)")
    parser.add_argument("--port", type=int, default=8080, help="dashboard port (default 8080; 0 picks a free one)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in (_commands_core, _commands_homotopy, _commands_periodic):
        module.register(sub)
    _commands_atlas.register(sub)
    return parser


def _merge_negative_values(argv: Sequence[str], parser: argparse.ArgumentParser) -> list[str]:
    """Let '--theta0 -0.47,1.79,-1.87' mean '--theta0=-0.47,1.79,-1.87'.

    argparse would take a value starting with '-' and containing commas for an option.
    """
    takes_value: set[str] = set()
    parsers = [parser]
    while parsers:
        p = parsers.pop()
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                parsers.extend(action.choices.values())
            elif action.nargs != 0:
                takes_value.update(action.option_strings)
    out: list[str] = []
    i = 0
    argv = list(argv)
    while i < len(argv):
        tok = argv[i]
        if tok in takes_value and i + 1 < len(argv) and _NUMBER_LIST.match(argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``redundancy-lab`` console script."""
    parser = build_parser()
    args = parser.parse_args(_merge_negative_values(sys.argv[1:] if argv is None else argv, parser))
    try:
        if args.command is None:
            from .dashboard import serve

            return serve(host=args.host, port=args.port)
        handler: Handler = args.handler
        return handler(args)
    except RedundancyError as exc:
        print(f"redundancy-lab: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("redundancy-lab: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `redundancy-lab sweep --json | head`
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
