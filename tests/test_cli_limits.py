"""The CLI's bounds, exit statuses, typed-start projection, and its behaviour as a process.

Bounds come from the one table in ``app/_limits.py`` and are quoted in the message; a
failed search exits 1 in text and ``--json`` mode alike; Ctrl-C while the modules load
and a closed stdout end without a traceback.
"""

from __future__ import annotations

import ast
import dataclasses
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from redundancy_lab.app import _limits
from redundancy_lab.app._exit import EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_INTERRUPTED, EXIT_OK, EXIT_SEARCH_FAILED
from redundancy_lab.app.cli import build_parser, main
from redundancy_lab.core import PAPER

APP = pathlib.Path(__file__).resolve().parents[1] / "app"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "--samples", "1e7"], "--samples must be between 2 and 20001, got 10000000"),
        (["sweep", "--samples", "1000000000000"], "--samples must be between 2 and 20001, got 1000000000000"),
        (["sweep", "--samples", "99999999999999999999"], "--samples must be between 2 and 20001, got 99999999999999999999"),
        (["sweep", "--samples", "9" * 5000], "--samples must be"),
        (["sweep", "--samples", "2.5"], "--samples must be a whole number, got '2.5'"),
        (["bench", "--naive-samples", "0"], "--naive-samples must be between 1 and 60, got 0"),
        (["bench", "--naive-samples", "-1"], "--naive-samples must be between 1 and 60, got -1"),
        (["bench", "--samples", "1"], "--samples must be between 2 and 20001, got 1"),
        (["catalog", "--samples", "1e9"], "--samples must be between 3 and 20001, got 1000000000"),
        (["solve", "--max-iter", "0"], "--max-iter must be between 1 and 10000, got 0"),
        (["lift", "--mu0", "0", "--max-iter", "1e5"], "--max-iter must be between 1 and 10000, got 100000"),
        (["lift", "--mu0", "0", "--steps", "-1"], "--steps must be between 0 and 10000, got -1"),
        (["local", "--cycles", "1e6"], "--cycles must be between 1 and 1000, got 1000000"),
        (["local", "--gain", "1e6"], "--gain must be between 0 and 100, got 1e+06"),
        (["local", "--gain", "nan"], "--gain must be a finite number, got 'nan'"),
        (["continue", "--class", "0", "--steps", "0"], "--steps must be between 1 and 10000, got 0"),
        (["continue", "--class", "0", "--turns", "1e9"], "--turns must be between -10 and 10, got 1e+09"),
        (["continue", "--class", "0", "--steps", "5000", "--turns", "5"], "must be between 1 and 20000, got 25000"),
        (["optimize-start", "--class", "1e300"], "--class must be between -1000 and 1000, got 100000000000…(301 digits)"),
        (["continue", "--class", "-1001"], "--class must be between -1000 and 1000, got -1001"),
        (["optimize-start", "--steps", "1e6"], "--steps must be between 8 and 4096, got 1000000"),
        (["solve", "--links", ",".join(["1"] * 101)], "the number of links must be between 3 and 100, got 101"),
        (["solve", "--theta1", "1e308"], "--theta1 must hold angles (rad) between -1000 and 1000, got 1e+308"),
        (["solve", "--radius", "1e999"], "--radius must be a finite number, got '1e999'"),
        (["solve", "--links", "1e150,1e150,1e150"], "--links must hold lengths between 0.001 and 1000, got 1e+150"),
        (["solve", "--links", "1e-9,1e-9,1e-9"], "--links must hold lengths between 0.001 and 1000, got 1e-09"),
        (["solve", "--masses", "1e308,1,1"], "--masses must hold masses between 0.001 and 1000, got 1e+308"),
        (["solve", "--center", "1e308"], "--center must be between -10000 and 10000, got 1e+308"),
        (["solve", "--mu0", "1e308"], "--mu0 must hold μ values (rad/s) between -1e+06 and 1e+06, got 1e+308"),
        (["sweep", "--mu-min", "-1e308"], "--mu-min must be between -1e+06 and 1e+06, got -1e+308"),
        (["continue", "--mu0", "1e7"], "--mu0 must be between -1e+06 and 1e+06, got 1e+07"),
        (["--port", "99999"], "--port must be between 0 and 65535, got 99999"),
        (["--port", "-1"], "--port must be between 0 and 65535, got -1"),
        (["--port", "70000"], "--port must be between 0 and 65535, got 70000"),
    ],
)
def test_every_bound_is_said_in_one_line(capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    assert main(argv) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "error: " in lines[0], captured.err


def test_the_limits_table_is_one_table_of_frozen_limits() -> None:
    limits = {name: v for name, v in vars(_limits).items() if isinstance(v, _limits.Limit)}
    assert len(limits) >= 12
    for name, limit in limits.items():
        assert limit.low <= limit.high, name
        with pytest.raises(dataclasses.FrozenInstanceError):
            limit.low = 0  # type: ignore[misc]
    source = (APP / "_limits.py").read_text()
    documented = {
        t.targets[0].id
        for t, d in zip(ast.parse(source).body, ast.parse(source).body[1:])
        if isinstance(t, ast.Assign) and isinstance(d, ast.Expr) and isinstance(d.value, ast.Constant)
    }
    assert set(limits) <= documented, "every bound needs a docstring saying why"


def test_a_failed_search_exits_1_in_json_mode_too(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", "--max-iter", "2"]) == EXIT_SEARCH_FAILED
    capsys.readouterr()
    assert main(["solve", "--max-iter", "2", "--json"]) == EXIT_SEARCH_FAILED
    out = json.loads(capsys.readouterr().out)
    assert out["converged"] is False and out["status"] == "max_iter" and out["iterations"] == 2


def test_an_empty_catalog_exits_1_and_still_prints(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["catalog", "--mu-min", "1", "--mu-max", "2", "--samples", "5", "--json"]) == EXIT_SEARCH_FAILED
    out = json.loads(capsys.readouterr().out)
    assert out["solutions"] == [] and out["mu_range"] == [1.0, 2.0]


def test_help_states_the_exit_statuses(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == EXIT_OK
    top = capsys.readouterr().out
    assert main(["solve", "--help"]) == EXIT_OK
    solve = capsys.readouterr().out
    for text in (top, solve):
        flat = " ".join(text.split())
        assert "exit status: 0 done; 1 the search failed" in flat and "2 bad input" in flat and "130 interrupted" in flat


def test_the_readme_rounded_start_is_projected_with_a_note(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", "--theta0=-0.47,1.79,-1.87", "--json"]) == EXIT_OK
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    theta0 = np.array(out["theta0"])
    arm, task = PAPER.arm(), PAPER.task()
    assert np.linalg.norm(arm.tip(theta0) - task.start_point) < 1e-11
    typed = np.array([-0.47, 1.79, -1.87])
    assert 1e-4 < np.linalg.norm(theta0 - typed) < 0.005 * np.sqrt(3)  # moved, by less than the rounding
    (line,) = captured.err.strip().splitlines()
    assert line.startswith("redundancy-lab: note: θ(t₀) = (-0.47, 1.79, -1.87)") and "projected onto the start fiber" in line
    assert out["converged"] and out["E"] < 1e-8 and out["homotopy_class"] == 0  # the class of solution C


def test_the_space_separated_form_is_projected_too(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", "--theta0", "-0.47,1.79,-1.87", "--json"]) == EXIT_OK
    assert json.loads(capsys.readouterr().out)["converged"]


def test_an_exact_start_is_used_unchanged_and_silently(capsys: pytest.CaptureFixture[str]) -> None:
    exact = PAPER.arm().two_link_ik(np.array([PAPER.theta1_ab]), PAPER.task().start_point, elbow="up")
    assert main(["solve", "--theta0", ",".join(repr(float(v)) for v in exact), "--json"]) == EXIT_OK
    captured = capsys.readouterr()
    assert captured.err == "" and json.loads(captured.out)["theta0"] == exact.tolist()


def test_a_start_far_off_the_fiber_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", "--theta0", "0.5,1.79,-1.87"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "away from the start point (5, 0)" in err and "only if it misses by ≤ 0.14" in err


def test_the_lift_target_is_projected_too(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["lift", "--mu0", "0", "--to-theta0=-0.47,1.79,-1.87", "--steps", "0", "--json"]) == EXIT_OK
    captured = capsys.readouterr()
    assert "target θ(t₀)" in captured.err and json.loads(captured.out)["target"]["status"] == "converged"


@pytest.mark.parametrize(
    ("host", "message"),
    [
        ("no.such.host.invalid", "--host 'no.such.host.invalid' is not an address of this machine"),
        ("", "--host must not be empty"),
        ("a\x00b", "--host 'a\\x00b' is not an address of this machine"),
    ],
)
def test_a_host_the_dashboard_cannot_listen_on_is_refused(capsys: pytest.CaptureFixture[str], host: str, message: str) -> None:
    assert main(["--host", host, "--port", "0"]) == EXIT_BAD_INPUT
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert message in line


def test_ipv6_hosts_are_bracketed_in_the_url() -> None:
    from redundancy_lab.app.dashboard._server import Dashboard

    class Server:  # the part of viser.ViserServer the Dashboard touches before .url
        def get_port(self) -> int:
            return 8080

        def on_client_connect(self, callback: object) -> None:
            pass

        def on_client_disconnect(self, callback: object) -> None:
            pass

    assert Dashboard(Server(), "::1").url == "http://[::1]:8080/"  # type: ignore[arg-type]
    assert Dashboard(Server(), "127.0.0.1").url == "http://127.0.0.1:8080/"  # type: ignore[arg-type]
    assert Dashboard(Server(), "::").url == "http://localhost:8080/"  # type: ignore[arg-type]


def _imports(path: pathlib.Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            names.append("." * node.level + (node.module or ""))
        elif isinstance(node, ast.Import):
            names.extend(a.name for a in node.names)
    return names


def test_commands_do_not_import_the_cli_and_app_uses_core_publicly() -> None:
    for path in sorted(APP.glob("*.py")):
        imports = _imports(path)
        assert not any(m.startswith("redundancy_lab.core._") for m in imports), f"{path.name} imports a private core module"
        if path.name != "cli.py":
            assert ".cli" not in imports and "redundancy_lab.app.cli" not in imports, f"{path.name} imports the cli"


def test_the_cli_module_loads_nothing_heavy() -> None:
    code = "import sys, redundancy_lab.app.cli; print(sorted({'numpy', 'numba', 'scipy'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_parser_builds_every_command() -> None:
    parser = build_parser()
    assert parser.parse_args(["sweep", "--samples", "1e3"]).samples == 1000


def _wait_for_numpy(proc: subprocess.Popen[str], timeout: float = 60.0) -> bool:
    """Wait until the child maps numpy's compiled core (it is importing the solver)."""
    maps = pathlib.Path(f"/proc/{proc.pid}/maps")
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        try:
            if "_multiarray_umath" in maps.read_text():
                return True
        except OSError:
            return False
        time.sleep(0.002)
    return False


@pytest.mark.skipif(not pathlib.Path("/proc/self/maps").exists(), reason="needs /proc to see the child's imports")
def test_ctrl_c_while_the_solver_loads_exits_130_without_a_traceback() -> None:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "redundancy_lab", "solve"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    if not _wait_for_numpy(proc):
        proc.kill()
        proc.communicate()
        pytest.fail("the child never loaded numpy")
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert err.strip() == "redundancy-lab: interrupted" and out == ""


def test_a_closed_stdout_exits_141_without_a_traceback() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "redundancy_lab", "sweep", "--samples", "20001", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.read(10) == b'{"mu": [-1'
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == EXIT_BROKEN_PIPE
    assert "Traceback" not in err and "Exception ignored" not in err, err
