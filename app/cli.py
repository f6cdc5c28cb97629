"""The ``redundancy-lab`` command line.

``redundancy-lab`` alone starts the dashboard; subcommands run the solver. Every
solver command takes the same task and start flags and ``--json``.

Exit statuses (the table in :mod:`._exit`): 0 done; 1 the command ran but its search
failed or found no solution (``--json`` still prints the result); 2 bad input, said in
one line on stderr (no traceback): unreadable numbers, counts outside their bound in
:mod:`._limits`, an unreachable task, a start far off the start fiber, a busy port;
3 internal error (a bug, one line; ``REDUNDANCY_LAB_TRACEBACK=1`` shows the traceback);
130 interrupted by Ctrl-C, also during the first imports; 141 stdout closed by its reader.

Imports. This module imports only the standard library at load time; numpy, numba
and the solver are imported inside :func:`main`, so a Ctrl-C while they load (the
first ~0.3 s, or the first compilation) is an exit 130 with one line, not a traceback.
Dependencies run one way: ``cli`` → ``_commands_*`` → ``_arguments`` → ``core``.
"""

from __future__ import annotations

import os
import signal
import sys


def _quiet_interrupt(signum: int, frame: object) -> None:
    """Ctrl-C before :func:`main` runs (while the modules load): one line, exit 130, no traceback."""
    os.write(2, b"redundancy-lab: interrupted\n")
    os._exit(130)


def _launched_as_program() -> bool:
    """Whether this process is ``redundancy-lab`` or ``python -m redundancy_lab`` (not a test importing us)."""
    spec = getattr(sys.modules.get("__main__"), "__spec__", None)
    launched = os.path.basename(sys.argv[0] if sys.argv else "").startswith("redundancy-lab")
    return launched or getattr(spec, "name", "") in ("redundancy_lab.__main__", "redundancy_lab.app.cli")


if _launched_as_program() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
    signal.signal(signal.SIGINT, _quiet_interrupt)  # before argparse, numpy and numba load

# The handler above goes first on purpose: these imports are the window it covers.
import argparse  # noqa: E402
import re  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from typing import NoReturn  # noqa: E402

from ._exit import EPILOG, EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_INTERNAL, EXIT_INTERRUPTED  # noqa: E402

Handler = Callable[[argparse.Namespace], int]

TRACEBACK_VARIABLE = "REDUNDANCY_LAB_TRACEBACK"
"""Environment variable: set to 1 to see the traceback of an internal error."""

MESSAGE_LENGTH = 400
"""Longest argparse error message shown (in characters); the rest is cut."""

_NUMBER_LIST = re.compile(r"^-[\d.]*\d[\d.eE+\-]*(,[+\-]?[\d.eE+\-]*)*$|^-(nan|inf)", re.IGNORECASE)
_BOUND_MESSAGE = re.compile(r"^argument ([^:]+): (must )")


def one_line(text: str) -> str:
    """``text`` on one line: control and line-separator characters shown escaped (``\\n``, ``\\x1e``)."""
    return "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in text)


def say(message: str) -> None:
    """``redundancy-lab: message`` on stderr, on one line."""
    print(f"redundancy-lab: {one_line(message)}", file=sys.stderr)


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (no usage block) and exit status 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``prog: error: message`` on one line and exit 2."""
        message = _BOUND_MESSAGE.sub(r"\1 \2", one_line(message))  # "--samples must be between …"
        if len(message) > MESSAGE_LENGTH:  # argparse quotes a bad choice or unknown argument whole
            message = f"{message[: MESSAGE_LENGTH - 1]}…"
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The full parser: dashboard flags plus one subparser per command."""
    from . import (
        _commands_atlas,
        _commands_core,
        _commands_dashboard,
        _commands_homotopy,
        _commands_periodic,
        _commands_track,
        _commands_workspace,
    )
    from ._arguments import count
    from ._limits import PORT

    parser = Parser(
        prog="redundancy-lab",
        description="Globally optimal redundancy resolution of a planar arm on a cyclic circle task. "
        "Without a command, starts the dashboard.",
        epilog=EPILOG,
    )
    parser.add_argument("--host", default="127.0.0.1", help="dashboard host (default 127.0.0.1; 0.0.0.0 shares it)")
    parser.add_argument(
        "--port",
        type=count(PORT),
        default=8080,
        help=f"dashboard port, {int(PORT.low)} to {int(PORT.high)} (default 8080; 0 picks a free one)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in (_commands_core, _commands_homotopy, _commands_periodic):
        module.register(sub)
    _commands_track.register(sub)
    _commands_atlas.register(sub)
    _commands_dashboard.register(sub)
    _commands_workspace.register(sub)
    for choice in sub.choices.values():
        if choice.epilog is None:
            choice.epilog = EPILOG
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


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's last flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout is not a real file (tests, embedding)
        pass


def _run(argv: Sequence[str] | None) -> int:
    if signal.getsignal(signal.SIGINT) is _quiet_interrupt:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # from here on Ctrl-C is a KeyboardInterrupt
    from redundancy_lab.core import RedundancyError  # numpy, numba: inside main's Ctrl-C handling

    from ._arguments import host_problem

    parser = build_parser()
    try:
        args = parser.parse_args(_merge_negative_values(sys.argv[1:] if argv is None else argv, parser))
    except SystemExit as exc:  # --help (0) or a parse error (2, already printed)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    try:
        if args.command is None:
            problem = host_problem(args.host)
            if problem is not None:
                raise RedundancyError(problem)
            from .dashboard import serve

            return serve(host=args.host, port=args.port)
        handler: Handler = args.handler
        return handler(args)
    except RedundancyError as exc:
        say(f"error: {exc}")
        return EXIT_BAD_INPUT


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``redundancy-lab`` console script; returns the exit status (see :mod:`._exit`)."""
    try:
        return _run(argv)
    except KeyboardInterrupt:
        say("interrupted")
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `redundancy-lab sweep --json | head`
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except Exception as exc:  # a bug: one line, not a traceback (unless asked for)
        if os.environ.get(TRACEBACK_VARIABLE, "") not in ("", "0"):
            raise
        say(f"internal error: {type(exc).__name__}: {exc} (a bug; {TRACEBACK_VARIABLE}=1 shows the traceback)")
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
