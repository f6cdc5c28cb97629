"""The flags every solver command shares, the argparse types, and the problem they describe.

The command modules (``_commands_*``) import from here; :mod:`.cli` imports them, so the
dependency runs one way: ``cli`` → ``_commands_*`` → ``_arguments`` → :mod:`redundancy_lab.core`.

Numbers are checked as they are read: a value that is not a finite number, or a count
outside its bound in :mod:`._limits`, is refused by argparse with a one-line message
that quotes the bound (exit status 2).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from redundancy_lab.core import PAPER, TIME_LAWS, Arm, CircleTask, Problem, RedundancyError, Task, start_configuration

from ._limits import (
    ANGLE,
    COORDINATE,
    CSV_BYTES,
    CSV_ROWS,
    LENGTH,
    LINKS,
    MASS,
    MU,
    OBSTACLE_RADIUS,
    OBSTACLES,
    RHO,
    START_ROUNDING,
    TASK_FREQUENCY,
    WEIGHT,
    Limit,
)

FloatArray = NDArray[np.float64]

SHOWN_TEXT = 40
"""Most characters of an unreadable value quoted (as a Python literal) in a message; longer ones are cut."""
ON_START_POINT = 1e-12
"""Relative tip miss (times l₁ + … + lₙ) below which a typed θ(t₀) is used unchanged."""
PROJECTION_NOTE = 1e-7
"""Joint-space distance (rad) a projected θ(t₀) must move before the CLI says so."""
PROJECTION_ITERATIONS = 20
"""Largest number of minimum-norm Newton steps of the projection onto the start fiber."""


def check(condition: bool, message: str) -> None:
    """Refuse bad input: raise :class:`RedundancyError` (exit 2 in the CLI) unless ``condition``."""
    if not condition:
        raise RedundancyError(message)


def note(message: str) -> None:
    """A one-line note on stderr (stdout stays the result, also with ``--json``)."""
    print(f"redundancy-lab: note: {message}", file=sys.stderr)


def _quoted(text: str) -> str:
    """``text`` as a quoted literal of at most ~:data:`SHOWN_TEXT` characters (escapes count too)."""
    if len(repr(text)) <= SHOWN_TEXT:
        return repr(text)
    k = SHOWN_TEXT
    while k > 1 and len(repr(text[:k])) > SHOWN_TEXT:
        k -= 1
    return f"{repr(text[:k])[:-1]}…{repr(text[:k])[-1]}"


def _float(text: str, what: str) -> float:
    try:
        value = float(text)
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"cannot read {_quoted(text)} as {what}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {_quoted(text)}")
    return value


def number(text: str) -> float:
    """Parse one finite float (argparse type); NaN, ±inf and overflow (1e999) are refused."""
    return _float(text, "a number")


def numbers(text: str) -> list[float]:
    """Parse '1,2.5,-3' into finite floats (argparse type)."""
    parts = [v for v in text.split(",") if v.strip() != ""]
    if not parts:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {_quoted(text)}")
    values = []
    for part in parts:
        try:
            values.append(_float(part, "comma-separated numbers"))
        except argparse.ArgumentTypeError:
            which = f" ({_quoted(part)} is not one)" if len(parts) > 1 else ""
            raise argparse.ArgumentTypeError(f"cannot read {_quoted(text)} as comma-separated finite numbers{which}") from None
    return values


def numbers_within(limit: Limit, what: str) -> Callable[[str], list[float]]:
    """An argparse type reading comma-separated finite floats, each inside ``limit``; ``what`` names them."""

    def parse(text: str) -> list[float]:
        values = numbers(text)
        for value in values:
            if limit.problem(value) is not None:
                raise argparse.ArgumentTypeError(f"must hold {what} between {limit.low:g} and {limit.high:g}, got {value:g}")
        return values

    parse.__name__ = "numbers"
    return parse


def weight_entries(text: str) -> list[float]:
    """Parse the n·n entries of a weight matrix, each |entry| within :data:`._limits.WEIGHT` or 0 (argparse type)."""
    values = numbers(text)
    for value in values:
        if value != 0.0 and WEIGHT.problem(abs(value)) is not None:
            raise argparse.ArgumentTypeError(
                f"must hold entries of magnitude between {WEIGHT.low:g} and {WEIGHT.high:g} (or 0), got {value:g}"
            )
    return values


def obstacle(text: str) -> list[float]:
    """Parse one disc 'X,Y,RADIUS' (argparse type).

    The centre must lie within :data:`._limits.COORDINATE`, the radius in :data:`._limits.OBSTACLE_RADIUS`.
    """
    values = numbers(text)
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"needs three numbers X,Y,RADIUS, got {len(values)} in {_quoted(text)}")
    for value in values[:2]:
        if COORDINATE.problem(value) is not None:
            raise argparse.ArgumentTypeError(f"the centre {COORDINATE.problem(value)}")
    if OBSTACLE_RADIUS.problem(values[2]) is not None:
        raise argparse.ArgumentTypeError(f"the radius {OBSTACLE_RADIUS.problem(values[2])}")
    return values


angles = numbers_within(ANGLE, "angles (rad)")
"""Comma-separated joint angles in radians, each inside :data:`._limits.ANGLE` (argparse type)."""
mus = numbers_within(MU, "μ values (rad/s)")
"""Comma-separated μ components, each inside :data:`._limits.MU` (argparse type)."""


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        pass  # '1e4', '2.0', or more than Python's 4300 digits
    try:
        value = float(text)
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"cannot read {_quoted(text)} as a whole number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite whole number, got {_quoted(text)}")
    if value != math.floor(value):
        raise argparse.ArgumentTypeError(f"must be a whole number, got {_quoted(text)}")
    return int(value)


def integer(text: str) -> int:
    """Parse a whole number (argparse type): '12', also '1e3' or '12.0'; '1.5' is refused."""
    return _integer(text)


def count(limit: Limit) -> Callable[[str], int]:
    """An argparse type reading a whole number inside ``limit`` (the bound is quoted when it is not)."""

    def parse(text: str) -> int:
        value = _integer(text)
        problem = limit.problem(value)
        if problem is not None:
            raise argparse.ArgumentTypeError(problem)
        return value

    parse.__name__ = "count"  # argparse names the type in some messages
    return parse


def bounded(limit: Limit) -> Callable[[str], float]:
    """An argparse type reading a finite float inside ``limit``."""

    def parse(text: str) -> float:
        value = number(text)
        problem = limit.problem(value)
        if problem is not None:
            raise argparse.ArgumentTypeError(problem)
        return value

    parse.__name__ = "number"
    return parse


def add_problem_arguments(parser: argparse.ArgumentParser) -> None:
    """The task, arm, cost and start flags every solver command shares."""
    g = parser.add_argument_group("task and arm (defaults: the paper's Task 1)")
    g.add_argument(
        "--links",
        type=numbers_within(LENGTH, "lengths"),
        default=list(PAPER.lengths),
        metavar="L1,L2,...",
        help=f"link lengths, {int(LINKS.low)} to {int(LINKS.high)} of them (default 3,2.5,2)",
    )
    g.add_argument(
        "--masses",
        type=numbers_within(MASS, "masses"),
        default=None,
        metavar="M1,M2,...",
        help="point masses at the link ends (default 1 each)",
    )
    g.add_argument("--radius", type=bounded(LENGTH), default=None, metavar="R", help="circle radius R (default 1)")
    g.add_argument("--center", type=bounded(COORDINATE), default=None, metavar="C", help="circle centre (C, 0) (default 6)")
    g.add_argument(
        "--task",
        default=None,
        metavar="SPEC",
        help="any closed path instead of --radius/--center: circle:CX,CY,R[,PHASE], ellipse:CX,CY,A,B[,TILT[,PHASE]], "
        "figure8:CX,CY,A,B, lissajous:CX,CY,A,B,P,Q[,DELTA] or csv:PATH (angles in rad; PHASE = angle of the start "
        "seen from the centre, default π)",
    )
    g.add_argument(
        "--time-law",
        choices=TIME_LAWS,
        default="constant",
        help="constant: the path parameter runs uniformly (default); rest-to-rest: starts and stops at rest",
    )
    g.add_argument("--clockwise", action="store_true", help="trace the task in the opposite sense (default counter-clockwise)")
    g.add_argument(
        "--cost",
        choices=("velocity", "weighted", "kinetic"),
        default="velocity",
        help="p = ½θ̇ᵀMθ̇ (+ ρg) with M = I, a constant W or the inertia M(θ) (default velocity)",
    )
    c = parser.add_argument_group("the whole cost p = ½θ̇ᵀMθ̇ + ρ g(θ) (eq. 6)")
    c.add_argument(
        "--weights",
        type=numbers_within(WEIGHT, "weights"),
        default=None,
        metavar="W1,W2,...",
        help="--cost weighted: the diagonal of W, one positive weight a joint",
    )
    c.add_argument(
        "--weight-matrix",
        type=weight_entries,
        default=None,
        metavar="W11,W12,...",
        help="--cost weighted: W as n·n numbers, row-major, symmetric positive definite",
    )
    c.add_argument("--rho", type=bounded(RHO), default=0.0, metavar="RHO", help="ρ of the potential term ρg (default 0)")
    c.add_argument(
        "--potential",
        choices=("none", "manipulability", "obstacles"),
        default="none",
        help="g = √det(JJᵀ) (ρ < 0 rewards it) or the obstacle penalty (default none)",
    )
    c.add_argument(
        "--obstacle",
        type=obstacle,
        action="append",
        default=None,
        metavar="X,Y,RADIUS",
        help=f"a disc for --potential obstacles (repeatable, up to {int(OBSTACLES.high)})",
    )
    s = parser.add_argument_group("start configuration θ(t₀) (default: θ₁ = π/4, elbow up: solutions A/B)")
    s.add_argument(
        "--theta0",
        type=angles,
        default=None,
        metavar="A,B,C",
        help="explicit θ(t₀) in radians; a rounded one is projected onto the start fiber (with a note)",
    )
    s.add_argument("--theta1", type=angles, default=None, metavar="X", help="θ₁ (θ₁..θₙ₋₂ for n > 3); the last two joints by IK")
    s.add_argument("--elbow", choices=("up", "down"), default="up", help="branch of the IK: up = θₙ < 0 (default, the paper's)")
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def _shown(theta: FloatArray) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in theta) + ")"


def project_start(arm: Arm, task: Task, theta: list[float] | FloatArray, *, name: str = "θ(t₀)") -> FloatArray:
    """A typed start configuration on the start fiber f⁻¹(x(t₀)): projected if it misses a little.

    A θ(t₀) typed with a few decimals puts the tip near, not on, the start point. If the
    miss is at most what errors of :data:`._limits.START_ROUNDING` rad in every angle
    could cause, θ is moved to the nearby fiber point by minimum-norm Newton steps
    θ ← θ − J⁺(θ)(f(θ) − x(t₀)) (to first order the fiber point nearest θ; angles are
    not wrapped, so the representative stays the typed one) and a note on stderr says
    how far. A start farther off is refused.

    Args:
        arm: The arm.
        task: The task; its start point x(t₀) is the target.
        theta: The typed joint angles, shape (n,).
        name: How the messages name the start (``"θ(t₀)"``, ``"target θ(t₀)"``).

    Returns:
        θ(t₀) with f(θ(t₀)) = x(t₀) to ~1e-12, shape (n,).

    Raises:
        RedundancyError: Wrong number of angles, a tip miss beyond the bound, or a
            projection that does not converge (a start at a singular configuration).
    """
    typed = np.asarray(theta, dtype=float).reshape(-1)
    check(typed.size == arm.n, f"{name} needs {arm.n} angles for a {arm.n}-link arm, got {typed.size}")
    x = task.start_point
    reach = float(arm.lengths.sum())
    miss = float(np.linalg.norm(arm.tip(typed) - x))
    if miss <= ON_START_POINT * reach:
        return typed
    lever = float(np.sum(np.arange(1, arm.n + 1) * arm.lengths))  # Σⱼ j·lⱼ ≥ Σₖ |tip − joint k|
    allowed = START_ROUNDING * lever
    point = f"({x[0] + 0.0:g}, {x[1] + 0.0:g})"
    check(
        miss <= allowed,
        f"{name} = {_shown(typed)} puts the tip {miss:.3g} away from the start point {point}; a typed start is "
        f"projected onto the start fiber only if it misses by ≤ {allowed:.3g} (angles rounded to ~{START_ROUNDING:g} rad)",
    )
    projected = typed.copy()
    for _ in range(PROJECTION_ITERATIONS):
        residual = arm.tip(projected) - x
        if float(np.linalg.norm(residual)) <= ON_START_POINT * reach:
            break
        projected = projected - np.linalg.pinv(arm.jacobian(projected)) @ residual
    left = float(np.linalg.norm(arm.tip(projected) - x))
    check(
        bool(np.all(np.isfinite(projected))) and left <= ON_START_POINT * reach,
        f"{name} = {_shown(typed)} could not be projected onto the start fiber (the tip stays {left:.3g} away): "
        "is it at a singular configuration?",
    )
    moved = float(np.linalg.norm(projected - typed))
    if moved > PROJECTION_NOTE:
        note(
            f"{name} = {_shown(typed)} puts the tip {miss:.3g} away from the start point {point}; "
            f"projected onto the start fiber: {name} = {_shown(projected)}, {moved:.3g} rad away"
        )
    return projected


_TASK_BOUNDS: dict[str, tuple[tuple[str, Limit], ...]] = {
    "circle": (("CX", COORDINATE), ("CY", COORDINATE), ("R", LENGTH), ("PHASE", ANGLE)),
    "ellipse": (("CX", COORDINATE), ("CY", COORDINATE), ("A", LENGTH), ("B", LENGTH), ("TILT", ANGLE), ("PHASE", ANGLE)),
    "figure8": (("CX", COORDINATE), ("CY", COORDINATE), ("A", LENGTH), ("B", LENGTH)),
    "lissajous": (
        ("CX", COORDINATE),
        ("CY", COORDINATE),
        ("A", LENGTH),
        ("B", LENGTH),
        ("P", TASK_FREQUENCY),
        ("Q", TASK_FREQUENCY),
        ("DELTA", ANGLE),
    ),
}
"""The bounds (:mod:`._limits`) of every ``--task`` parameter, in order."""


def task_from_spec(spec: str, *, time_law: str = "constant", clockwise: bool = False) -> Task:
    """The task of a ``--task`` SPEC, each number inside its bound of :mod:`._limits` (csv: size and rows)."""
    family, _, rest = spec.partition(":")
    bounds = _TASK_BOUNDS.get(family.strip().lower())
    if bounds is not None:
        for text, (name, limit) in zip(rest.split(","), bounds, strict=False):
            try:
                value = float(text)
            except ValueError:
                continue  # the core names the unreadable number
            problem = limit.problem(int(value) if limit.integer and value == int(value) else value)
            if math.isfinite(value) and problem is not None:
                raise RedundancyError(f"--task {family}: {name} {problem}")
    return Task.from_spec(
        spec, time_law=time_law, clockwise=clockwise, max_bytes=int(CSV_BYTES.high), max_rows=int(CSV_ROWS.high)
    )


def task_from_args(args: argparse.Namespace) -> Task:
    """The task of the flags: ``--task`` SPEC, or eq. (24)'s circle from ``--radius``/``--center`` (default R = 1, C = 6)."""
    law = getattr(args, "time_law", "constant")
    clockwise = bool(getattr(args, "clockwise", False))
    spec = getattr(args, "task", None)
    if spec is not None:
        if args.radius is not None or args.center is not None:
            raise RedundancyError("give either --task or --radius/--center, not both")
        return task_from_spec(spec, time_law=law, clockwise=clockwise)
    radius = 1.0 if args.radius is None else args.radius
    center = 6.0 if args.center is None else args.center
    if law == "constant" and not clockwise:
        return CircleTask.create(radius, center)
    return Task.circle(center, 0.0, radius, time_law=law, clockwise=clockwise)


def with_task(record: dict, problem: Problem) -> dict:
    """``record`` with the ``task`` object of the problem's task added (the ``--json`` contract: keys are only added)."""
    if "task" not in record:
        record = {**record, "task": problem.task.to_json()}
    return record


def problem_from_args(args: argparse.Namespace) -> Problem:
    """Build and validate the :class:`core.Problem` the flags describe."""
    if len(args.links) > LINKS.high:
        raise RedundancyError(f"--links: the number of links {LINKS.problem(len(args.links))}")
    arm = Arm.create(args.links, args.masses)
    task = task_from_args(args)
    if args.theta0 is not None and args.theta1 is not None:
        raise RedundancyError("give either --theta0 or --theta1, not both")
    task.check_workspace(arm)  # before the start, so an unreachable task is what gets reported
    if args.theta0 is not None:
        theta0 = project_start(arm, task, args.theta0)
    else:
        if args.theta1 is None and arm.n != 3:
            raise RedundancyError(f"for {arm.n} links give --theta0 or --theta1 with {arm.n - 2} values")
        head = [PAPER.theta1_ab] if args.theta1 is None else args.theta1
        theta0 = start_configuration(arm, task, np.asarray(head), elbow=args.elbow)
    obstacles = getattr(args, "obstacle", None) or []
    if len(obstacles) > OBSTACLES.high:
        raise RedundancyError(f"--obstacle: the number of discs {OBSTACLES.problem(len(obstacles))}")
    return Problem.create(
        arm,
        task,
        theta0,
        cost=args.cost,
        weights=getattr(args, "weights", None),
        weight_matrix=getattr(args, "weight_matrix", None),
        rho=getattr(args, "rho", 0.0),
        potential=getattr(args, "potential", "none"),
        obstacles=obstacles,
    )


def host_problem(host: str) -> str | None:
    """Why the dashboard cannot listen on ``host`` (not a name or address of this machine), or ``None``.

    Checked before the server starts: viser would otherwise fail in a background thread
    and leave the command waiting.
    """
    import socket

    if not host.strip():
        return "--host must not be empty (127.0.0.1: this machine only; 0.0.0.0: every interface)"
    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM)[0]
        with socket.socket(family, kind, proto) as sock:
            sock.bind(address)
    except (OSError, UnicodeError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        return f"--host {host!r} is not an address of this machine: {reason}"
    return None
