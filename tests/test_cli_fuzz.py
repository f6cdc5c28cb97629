"""Property-based: whatever argv a user types, the CLI ends with an exit status and at most one line.

Hypothesis drives ``main(argv)`` with generated argv built from the real parser's option
strings, number-ish strings (huge, tiny, NaN, ±inf, 20-digit integers, '1e7', lists) and
junk text. Every run must end in exit 0 or 1 (valid input) or exit 2 with a one-line
``error:`` message: never a traceback, an internal error (exit 3) or an escaping exception.

To stay fast, the commands that take seconds for valid input (``bench``, ``reproduce``,
``catalog``, ``lift``, ``continue``, ``optimize-start``, ``local``) get a circle far
outside the workspace appended (the last value of a flag wins), so they are refused
after every generated flag has been read and checked; ``solve`` and ``sweep`` run for
real, on whatever the generated flags describe. The dashboard is replaced by a stub.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import types
import warnings

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from redundancy_lab.app import _arguments
from redundancy_lab.app._limits import SWEEP_SAMPLES
from redundancy_lab.app.cli import build_parser, main

PARSER = build_parser()
SUBPARSERS = next(a for a in PARSER._actions if isinstance(a, argparse._SubParsersAction)).choices
HELP = ("-h", "--help")
"""Left out of the generated flags (help always exits 0 and would hide the rest); one example in ten adds it."""
TOP_OPTIONS = sorted(s for a in PARSER._actions for s in a.option_strings if s not in HELP)
OPTIONS = {name: sorted(s for a in p._actions for s in a.option_strings if s not in HELP) for name, p in SUBPARSERS.items()}
CHEAP = ("solve", "sweep")
REFUSED_TAIL = ["--links", "3,2.5,2", "--masses", "1,1,1", "--center", "1e9"]
"""Appended to the expensive problem commands: a circle no arm of the pool can reach."""
NO_PROBLEM_TAIL = ["--definitely-not-a-flag"]
"""Appended to bench/reproduce, which take no task: refused as an unrecognised argument."""

SPECIAL_NUMBERS = [
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "7",
    "1e7",
    "1e12",
    "1000000000000",
    "99999999999999999999",
    "9" * 5000,
    "1e308",
    "-1e308",
    "1e309",
    "1e-300",
    "5e-324",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "0.5",
    "1.5",
    "2.0",
    "1e",
    "--",
    "-",
    "",
    " ",
    "0x10",
    "1_000",
    "\uff15",  # a full-width digit five
    "1,2,3",
    "3,2.5,2",
    "1,1,1,1",
    "-0.47,1.79,-1.87",
    "0.7854,-0.8488,-1.3143",
    "1,,2",
    ",",
    "1;2",
    "1e-9,1e-9,1e-9",
    "1e308,1,1",
    "nan,1,1",
    "-6",
    "65536",
    "8080",
    "::1",
]


def _float_text(x: float) -> str:
    return repr(x)


number_text = st.one_of(
    st.sampled_from(SPECIAL_NUMBERS),
    st.integers(min_value=-5, max_value=60).map(str),
    st.floats(min_value=-1e3, max_value=1e3, allow_nan=False).map(_float_text),
    st.lists(st.floats(min_value=-10, max_value=10, allow_nan=False), min_size=1, max_size=4).map(
        lambda xs: ",".join(repr(x) for x in xs)
    ),
)
junk_text = st.text(max_size=12)


def _tokens(options: list[str]) -> st.SearchStrategy[list[str]]:
    pair = st.tuples(st.sampled_from(options), st.one_of(number_text, junk_text)).map(list)
    joined = st.tuples(st.sampled_from(options), number_text).map(lambda t: [f"{t[0]}={t[1]}"])
    alone = st.one_of(st.sampled_from(options), number_text, junk_text).map(lambda t: [t])
    return st.lists(st.one_of(pair, pair, joined, alone), max_size=6).map(lambda parts: [t for p in parts for t in p])


@st.composite
def argvs(draw: st.DrawFn) -> list[str]:
    """An argv: optional top-level flags, usually a command, then flags and junk."""
    head = draw(st.lists(st.sampled_from(TOP_OPTIONS), max_size=1))
    argv = [t for flag in head for t in (flag, draw(number_text))]
    command = draw(st.one_of(st.sampled_from(sorted(SUBPARSERS)), st.sampled_from(CHEAP), st.sampled_from(CHEAP), st.none()))
    if command is None:
        argv += draw(_tokens(TOP_OPTIONS))
    else:
        argv += [command, *draw(_tokens(OPTIONS[command]))]
    if draw(st.integers(0, 9)) == 5:  # not 0: hypothesis favours the ends of a range
        argv.insert(draw(st.integers(0, len(argv))), draw(st.sampled_from(HELP)))
    if command is None:
        return argv
    if command in ("bench", "reproduce"):
        argv += NO_PROBLEM_TAIL
    elif command not in CHEAP:
        argv += REFUSED_TAIL
    return argv


@pytest.fixture(autouse=True, scope="module")
def _scratch_directory(tmp_path_factory: pytest.TempPathFactory):
    """Every generated command runs in a scratch directory: what a command writes by default (``atlas`` creates its
    dataset ``atlas.parquet`` in the working directory, even for a refused grid) lands there, not in the checkout."""
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("fuzz"))
    try:
        yield
    finally:
        os.chdir(here)


@contextlib.contextmanager
def _stub_dashboard():
    """Replace the dashboard module with one whose serve() returns at once."""
    stub = types.ModuleType("redundancy_lab.app.dashboard")
    stub.serve = lambda *, host, port: 0  # type: ignore[attr-defined]
    name = "redundancy_lab.app.dashboard"
    saved = sys.modules.get(name)
    sys.modules[name] = stub
    try:
        yield
    finally:
        if saved is None:
            del sys.modules[name]
        else:
            sys.modules[name] = saved


def run(argv: list[str]) -> tuple[int, str, str]:
    """``main(argv)`` with stdout/stderr captured; any exception escaping it fails the test."""
    out, err = io.StringIO(), io.StringIO()
    with _stub_dashboard(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
        warnings.simplefilter("error")  # a leaked RuntimeWarning is a failure too
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(argvs())
def test_any_argv_ends_cleanly(argv: list[str]) -> None:
    code, _, err = run(argv)
    command = next((t for t in argv if t in SUBPARSERS), "dashboard")
    event(f"{command}: exit {code}{' (help)' if '-h' in argv or '--help' in argv else ''}")
    assert code in (0, 1, 2), f"exit {code} for {argv!r}: {err}"
    assert "Traceback" not in err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "error: " in lines[0], f"{argv!r} → {err!r}"
    else:
        assert all(line.startswith("redundancy-lab: note: ") for line in err.strip().splitlines() if line), err


@settings(max_examples=400, deadline=None)
@given(st.one_of(number_text, junk_text, st.text()))
def test_every_argparse_type_reads_or_refuses_in_one_line(text: str) -> None:
    parsers = [
        _arguments.number,
        _arguments.numbers,
        _arguments.angles,
        _arguments.integer,
        _arguments.count(SWEEP_SAMPLES),
        _arguments.bounded(_arguments.Limit(0.0, 100.0, integer=False)),
    ]
    for parse in parsers:
        try:
            parse(text)
        except argparse.ArgumentTypeError as exc:
            message = str(exc)
            assert message and message.isprintable() and len(message) < 200, message


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "--samples", "9" * 5000],
        ["solve", "--radius", "9" * 400],
        ["solve", "--theta0", "\n1,2,3"],
        ["solve", "--bogus\nflag"],
        ["--port", "\n"],
        ["solve", "--cost", "x" * 5000],
        ["solve", "y" * 5000],
    ],
)
def test_hostile_tokens_give_one_line(argv: list[str]) -> None:
    code, _, err = run(argv)
    assert code == 2 and len(err.strip().splitlines()) == 1 and len(err) < 500, err
