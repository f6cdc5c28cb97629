"""CLI command workspace: where a task lies in the arm's workspace, its critical radii, and a plot."""

from __future__ import annotations

import argparse
from typing import Any

from redundancy_lab.core import Arm, RedundancyError, Task, critical_distances

from ._arguments import add_problem_arguments, task_from_args
from ._limits import LINKS
from ._output import dump_json, table


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``workspace`` subcommand."""
    p = sub.add_parser(
        "workspace",
        help="the task against the workspace and the critical radii |l₁ ± l₂ ± l₃| (and a plot)",
        description="The range of |x(t)| of the task, the first t where it leaves the reachable annulus (if it "
        "does), every t where it crosses a critical radius |l₁ ± l₂ ± l₃| of a 3-link arm (there the self-motion "
        "fiber changes shape and homotopy classes are not defined), and with --html the workspace plot.",
    )
    add_problem_arguments(p)
    p.add_argument("--html", default=None, metavar="FILE", help="write the workspace figure as a standalone HTML page")
    p.set_defaults(handler=run_workspace)


def workspace_record(arm: Arm, task: Task) -> dict[str, Any]:
    """The ``workspace`` JSON object."""
    inner, outer = arm.reach
    near, far = task.distance_range()
    try:
        task.check_workspace(arm)
        problem = None
    except RedundancyError as exc:
        problem = str(exc)
    critical = [float(d) for d in critical_distances(arm)[1:]] if arm.n == 3 else []
    crossings = [{"radius": d, "t": t} for d in critical for t in task.crossings(d)]
    return {
        "task": task.to_json(),
        "reach": [inner, outer],
        "distance_range": [near, far],
        "in_workspace": problem is None,
        "workspace_problem": problem,
        "critical_radii": critical,
        "crossings": crossings,
        "base_winding": task.base_winding(),
    }


def run_workspace(args: argparse.Namespace) -> int:
    """``redundancy-lab workspace``."""
    if len(args.links) > LINKS.high:
        raise RedundancyError(f"--links: the number of links {LINKS.problem(len(args.links))}")
    arm = Arm.create(args.links, args.masses)
    task = task_from_args(args)
    record = workspace_record(arm, task)
    if args.html is not None:
        from .figures import to_html, workspace_figure

        try:
            with open(args.html, "w", encoding="utf-8") as fh:
                fh.write(to_html(workspace_figure(arm, task)))
        except OSError as exc:
            raise RedundancyError(f"--html: cannot write {args.html!r}: {exc.strerror or exc}") from None
        record["html"] = args.html
    if args.json:
        dump_json(record)
        return 0
    print(f"task {task.describe()} ({task.harmonics} harmonic{'s' if task.harmonics > 1 else ''})")
    near, far = record["distance_range"]
    print(f"|x(t)| from {near:.6g} to {far:.6g}; reach {record['reach'][0]:g} to {record['reach'][1]:g}")
    print("in the workspace" if record["in_workspace"] else f"not in the workspace: {record['workspace_problem']}")
    if record["crossings"]:
        print(table(["critical radius", "crossed at t"], [(c["radius"], c["t"]) for c in record["crossings"]]))
    elif record["critical_radii"]:
        print("crosses no critical radius (" + ", ".join(f"{d:g}" for d in record["critical_radii"]) + ")")
    if "html" in record:
        print(f"wrote {record['html']}")
    return 0
