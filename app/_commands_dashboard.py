"""CLI command ``dashboard``: the dashboard (as ``redundancy-lab`` alone starts it), optionally with an atlas dataset.

``redundancy-lab dashboard --atlas DIR`` adds the Parquet dataset at DIR (made by
``redundancy-lab atlas``; reading it needs the ``atlas`` extra) to the Atlas tab beside
the bundled atlas of Task 1's neighbourhood. The dataset is read and checked before the
server starts: a missing, partial or damaged one is a one-line error (exit 2).
"""

from __future__ import annotations

import argparse

from redundancy_lab.core import RedundancyError

from ._arguments import count, host_problem
from ._limits import PORT


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``dashboard`` subcommand."""
    p = sub.add_parser(
        "dashboard",
        help="start the dashboard (as redundancy-lab alone does), optionally with an atlas dataset",
        description="Serve the dashboard on the paper's Task 1. --atlas DIR adds an atlas dataset (redundancy-lab atlas) "
        "to its Atlas tab, beside the bundled atlas of Task 1's neighbourhood.",
    )
    # SUPPRESS: `redundancy-lab --port N dashboard` keeps the N given before the command
    p.add_argument("--host", default=argparse.SUPPRESS, help="dashboard host (default 127.0.0.1; 0.0.0.0 shares it)")
    p.add_argument(
        "--port",
        type=count(PORT),
        default=argparse.SUPPRESS,
        help=f"dashboard port, {int(PORT.low)} to {int(PORT.high)} (default 8080; 0 picks a free one)",
    )
    p.add_argument(
        "--atlas",
        default=None,
        metavar="DIR",
        help="an atlas dataset directory for the Atlas tab (needs pip install 'redundancy-lab[atlas]')",
    )
    p.set_defaults(handler=run_dashboard)


def run_dashboard(args: argparse.Namespace) -> int:
    """``redundancy-lab dashboard``."""
    from ._atlas_source import open_source

    problem = host_problem(args.host)
    if problem is not None:
        raise RedundancyError(problem)
    if args.atlas is None:
        from .dashboard import serve

        return serve(host=args.host, port=args.port)
    source = open_source(args.atlas)  # a missing, partial or damaged dataset: one line, before anything starts
    from .dashboard import serve

    return serve(host=args.host, port=args.port, atlas=[source])
