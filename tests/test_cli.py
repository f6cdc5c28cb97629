"""The CLI contract: flags, --json keys, negative values, exit status 2 on bad input."""

from __future__ import annotations

import subprocess
import sys

import pytest

from redundancy_lab.app.cli import main

from .helpers import run_json

SOLVE_KEYS = {
    "mu_f",
    "E",
    "r",
    "iterations",
    "status",
    "converged",
    "theta0",
    "theta_dot0",
    "Z",
    "manipulability",
    "velocity_mismatch",
    "min_singular_value",
    "history",
}


def test_solve_json_contract(capsys) -> None:
    out = run_json(capsys, "solve")
    assert out.keys() >= SOLVE_KEYS
    assert out["status"] == "converged" and out["converged"] is True
    assert len(out["mu_f"]) == 1 and out["mu_f"][0] == pytest.approx(-0.034507, abs=5e-7)
    assert len(out["Z"]) == 3 and all(len(row) == 1 for row in out["Z"])
    assert out["E"] < 1e-8
    assert out["history"][0]["mu"] == [0.0] and {"k", "mu", "H", "sigma", "E"} <= out["history"][0].keys()
    assert out["iterations"] == len(out["history"]) - 1


@pytest.mark.parametrize("form", ["equals", "separate"])
def test_negative_values_work_in_both_forms(capsys, form) -> None:
    theta1 = "-0.47123889803846897"  # −0.15π: the C/D start
    argv = [f"--theta1={theta1}", "--mu0=-6"] if form == "equals" else ["--theta1", theta1, "--mu0", "-6"]
    out = run_json(capsys, "solve", *argv)
    assert out["mu_f"][0] == pytest.approx(-6.47615, abs=5e-5)
    assert out["theta0"][0] == pytest.approx(-0.47124, abs=1e-5)


def test_explicit_theta0_with_negative_values(capsys) -> None:
    exact = run_json(capsys, "solve", "--theta1", "0.7853981633974483")["theta0"]
    arg = ",".join(repr(v) for v in exact)
    out = run_json(capsys, "solve", "--theta0", arg, "--method", "newton")
    assert out["mu_f"][0] == pytest.approx(-0.034507, abs=5e-7)


def test_sweep_json_contract(capsys) -> None:
    out = run_json(capsys, "sweep", "--samples", "41")
    assert {"mu", "E", "r", "failed", "elapsed_s"} <= out.keys()
    assert len(out["mu"]) == len(out["E"]) == len(out["r"]) == len(out["failed"]) == 41
    assert out["mu"][0] == pytest.approx(-15.2384507, abs=1e-6) and out["mu"][-1] == pytest.approx(15.2384507, abs=1e-6)
    assert out["failed"] == [None] * 41
    assert out["elapsed_s"] > 0


def test_sweep_marks_failed_samples_with_null_and_a_reason(capsys) -> None:
    out = run_json(capsys, "sweep", "--samples", "3", "--mu-min", "0", "--mu-max", "2e5")
    assert out["failed"][0] is None and out["E"][0] is not None
    assert out["E"][2] is None and "steps" in out["failed"][2]


def test_kinetic_cost_solve(capsys) -> None:
    out = run_json(capsys, "solve", "--cost", "kinetic")
    assert out["mu_f"][0] == pytest.approx(0.00971, abs=5e-6)
    assert out["cost"] == "kinetic"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["solve", "--radius", "3"], "leaves the workspace"),
        (["solve", "--theta0", "-0.3,1.79,-1.87"], "away from the start point"),
        (["solve", "--sigma", "1.5"], "σ must lie in (0, 1)"),
        (["solve", "--links", "3,2.5"], "at least 3 links"),
        (["solve", "--links", "3,-2.5,2"], "--links must hold lengths between 0.001 and 1000, got -2.5"),
        (["solve", "--masses", "1,0,1"], "--masses must hold masses between 0.001 and 1000, got 0"),
        (["solve", "--radius", "-1"], "--radius must be between 0.001 and 1000, got -1"),
        (["solve", "--mu0", "nan"], "finite"),
        (["sweep", "--samples", "1"], "--samples must be between 2 and 20001, got 1"),
        (["solve", "--theta1", "3.14159"], "cannot reach"),
    ],
)
def test_bad_input_exits_2_with_a_short_message(capsys, argv, message) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 2


def test_unparsable_number_exits_2() -> None:
    cmd = [sys.executable, "-m", "redundancy_lab", "solve", "--radius", "one"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 2
    assert "cannot read 'one' as a number" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_human_output_is_a_readable_summary(capsys) -> None:
    assert main(["solve", "--mu0", "5"]) == 0
    out = capsys.readouterr().out
    assert "converged" in out and "4.88271" in out and "rad/s" in out
