"""The catalog, lift and continue commands (app._commands_homotopy) through app.cli.main."""

from __future__ import annotations

import itertools
import math

import pytest

from redundancy_lab.app.cli import main
from redundancy_lab.core import Problem, search

from .helpers import run_json

SOLUTION_KEYS = {"mu_f", "homotopy_class", "E", "r", "velocity_mismatch", "min_singular_value"}
CD = f"{-0.15 * math.pi!r}"


def test_catalog_json(capsys: pytest.CaptureFixture[str], problem_ab: Problem) -> None:
    out = run_json(capsys, "catalog")
    assert {"solutions", "traps", "elapsed_s", "gaps", "mu_range"} <= set(out)
    assert all(set(s) >= SOLUTION_KEYS for s in out["solutions"])
    assert [s["homotopy_class"] for s in out["solutions"]] == [2, 1, 0, -1, -2]
    a_mu = float(search(problem_ab, 0.0, tol=1e-10, max_iter=400).mu_f[0])
    assert any(abs(s["mu_f"] - a_mu) < 1e-7 and s["homotopy_class"] == 0 for s in out["solutions"])
    assert all(s["E"] < 1e-10 for s in out["solutions"])
    assert out["traps"] and all(t["E"] > 1e-3 for t in out["traps"])
    assert out["mu_range"][1] == pytest.approx(problem_ab.manipulability)


def test_catalog_table_and_range(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["catalog", "--mu-min", "3", "--mu-max", "6"]) == 0
    text = capsys.readouterr().out
    assert "class" in text and "4.88271" in text and "1 solutions" in text


def test_catalog_text_cuts_long_tables_and_says_so(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    from redundancy_lab.app import _commands_homotopy

    assert main(["catalog"]) == 0
    full = capsys.readouterr().out
    monkeypatch.setattr(_commands_homotopy, "LISTED", 2)
    assert main(["catalog"]) == 0
    cut = capsys.readouterr().out
    traps = [line for line in full.splitlines() if line.endswith(" no") or line.endswith(" yes")]
    shown = [line for line in cut.splitlines() if line in traps]
    n_traps = int(full.rsplit(" traps;", 1)[0].rsplit(" ", 1)[1])
    assert n_traps > 2 and f"… and {n_traps - 2} more traps (all of them in --json)" in cut
    assert len(shown) == len(traps) - (n_traps - 2)  # the solutions' rows and two traps


def test_catalog_kinetic_and_cd_start(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(capsys, "catalog", "--cost", "kinetic", "--mu-min", "-1", "--mu-max", "1")
    zero = [s for s in out["solutions"] if s["homotopy_class"] == 0]
    assert len(zero) == 1 and zero[0]["mu_f"] == pytest.approx(0.00971, abs=5e-6)
    out = run_json(capsys, "catalog", "--theta1", CD)
    assert [s["homotopy_class"] for s in out["solutions"]] == [1, 0, -1]


def test_lift_a_to_c(capsys: pytest.CaptureFixture[str], problem_cd: Problem) -> None:
    out = run_json(capsys, "lift", "--mu0", "0", "--to-theta1", CD)
    c_mu = float(search(problem_cd, 0.0, tol=1e-10, max_iter=400).mu_f[0])
    assert out["target"]["mu_f"] == pytest.approx(c_mu, abs=1e-9)
    assert out["source"]["homotopy_class"] == out["target"]["homotopy_class"] == 0
    assert out["agree"] is True and out["continued_agrees"] is True
    assert main(["lift", "--mu0", "0", "--to-theta0", ",".join(repr(float(v)) for v in problem_cd.theta0)]) == 0
    assert "same class" in capsys.readouterr().out


def test_lift_with_negative_explicit_starts(capsys: pytest.CaptureFixture[str], problem_ab: Problem, problem_cd: Problem) -> None:
    src = ",".join(repr(float(v)) for v in problem_cd.theta0)
    dst = ",".join(repr(float(v)) for v in problem_ab.theta0)
    out = run_json(capsys, "lift", "--theta0", src, "--mu0", "-6", "--to-theta0", dst, "--steps", "0")
    assert out["source"]["homotopy_class"] == 1  # D
    assert out["continued"] is None


def test_continue_json(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(capsys, "continue", "--class", "0", "--steps", "12")
    assert out["complete"] is True and out["closes"] is True and out["failure"] is None
    assert len(out["points"]) == 13
    assert {"s", "mu_f", "r", "velocity_mismatch", "dr_ds", "homotopy_class"} <= set(out["points"][0])
    assert {p["homotopy_class"] for p in out["points"]} == {0}
    assert out["step_time_mean_s"] < 0.5
    assert out["folds"] == [] and out["winding"] == 1


def test_continue_json_lists_the_folds_passed(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ("continue", "--cost", "kinetic", "--radius", "1.5", "--center", "5.5", "--class", "-1")
    out = run_json(capsys, *argv)
    assert out["complete"] is True and out["closes"] is True and out["winding"] == 1
    assert [round(f["s"], 3) for f in out["folds"]] == [3.656, 3.554]
    assert all(set(f) == {"s", "mu_f"} for f in out["folds"])
    s = [p["s"] for p in out["points"]]
    assert max(s) > out["folds"][0]["s"] - 1e-9 and any(b < a for a, b in itertools.pairwise(s))  # back in s


def test_continue_table_kinetic(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["continue", "--mu0", "0", "--cost", "kinetic", "--steps", "40", "--turns", "0.1"]) == 0
    text = capsys.readouterr().out
    assert "class followed" in text and "cost=kinetic" in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["lift", "--mu0", "0"], "--to-theta0 or --to-theta1"),
        (["lift", "--mu0", "0", "--to-theta0", "0.1,0.2,0.3"], "start point"),
        (["continue"], "--class K or --mu0"),
        (["continue", "--class", "9", "--steps", "2"], "class 9"),
        (["catalog", "--samples", "2"], "--samples must be between 3 and 20001, got 2"),
        (["catalog", "--mu-min", "5", "--mu-max", "1"], "mu_min < mu_max"),
        (["catalog", "--center", "4", "--radius", "0.8", "--theta1", "0.3"], "folded bound"),
    ],
)
def test_bad_input_exits_2(capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("redundancy-lab") and "error: " in err and message in err
    assert len(err.strip().splitlines()) == 1


def test_class_and_mu0_are_exclusive() -> None:
    assert main(["continue", "--class", "0", "--mu0", "0"]) == 2


RECORD_KEYS = {"mu_f", "theta0", "E", "r", "velocity_mismatch", "min_singular_value", "homotopy_class", "class_reason", "winding"}
"""The keys of one periodic solution, written the same way by every command (app._records.solution_record)."""


def test_every_command_writes_a_solution_with_the_same_keys(capsys: pytest.CaptureFixture[str]) -> None:
    records = {
        "catalog": run_json(capsys, "catalog")["solutions"],
        "continue": run_json(capsys, "continue", "--class", "0", "--steps", "6")["points"],
        "lift": [run_json(capsys, "lift", "--mu0", "0", "--to-theta1", CD, "--steps", "0")["source"]],
        "track": run_json(capsys, "track", "--param", "center", "--to", "5.95", "--mu0", "5")["points"],
        "optimize-start": [run_json(capsys, "optimize-start")],
    }
    for command, rows in records.items():
        assert rows, command
        for row in rows:
            assert set(row) >= RECORD_KEYS, (command, sorted(RECORD_KEYS - set(row)))
            assert len(row["theta0"]) == 3 and row["E"] < 1e-8, command
            assert row["homotopy_class"] is not None or row["class_reason"], command
            mu = row["mu_f"]
            assert isinstance(mu, float) or (command == "optimize-start" and len(mu) == 1), command
