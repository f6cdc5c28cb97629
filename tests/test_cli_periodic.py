"""CLI contract of `local` and `optimize-start`: --json keys, both costs, exit 2 on bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.app.cli import main

from .helpers import run_json

LOCAL_KEYS = {"cycles", "global", "theta0", "n_cycles", "gradient", "gain", "home", "cost"}
LOCAL_CYCLE_KEYS = {"k", "drift", "cost_velocity", "cost_kinetic"}
LOCAL_GLOBAL_KEYS = {"mu_f", "r", "drift", "drift_continued", "velocity_mismatch"}
OPTIMUM_KEYS = {
    "theta0",
    "mu_f",
    "r",
    "velocity_mismatch",
    "closure_error_5",
    "closure_errors",
    "s",
    "homotopy_class",
    "r_of_solution_at_given_start",
    "minima",
    "scan",
    "given",
}


def test_local_json_contract(capsys) -> None:
    out = run_json(capsys, "local", "--cycles", "2")
    assert out.keys() >= LOCAL_KEYS
    assert [c["k"] for c in out["cycles"]] == [1, 2]
    assert all(c.keys() >= LOCAL_CYCLE_KEYS for c in out["cycles"])
    assert out["cycles"][0]["drift"] == pytest.approx(0.01187, abs=2e-5)
    glob = out["global"]
    assert glob.keys() >= LOCAL_GLOBAL_KEYS
    assert glob["mu_f"][0] == pytest.approx(-0.0345067, abs=1e-7)
    assert len(glob["drift"]) == 2 and max(glob["drift"]) < 1e-7
    assert out["gradient"] == "none" and out["home"] is None


def test_local_home_gradient_with_kinetic_cost(capsys) -> None:
    out = run_json(
        capsys, "local", "--cycles", "1", "--gradient", "home", "--gain", "2", "--home", "0.7,-0.8,-1.3", "--cost", "kinetic"
    )
    assert out["gradient"] == "home" and out["gain"] == 2.0 and out["home"] == [0.7, -0.8, -1.3]
    assert out["cost"] == "kinetic"
    assert out["global"]["mu_f"][0] == pytest.approx(0.0097109, abs=1e-6)
    assert out["global"]["r"] == out["global"]["cost_kinetic"]


def test_local_human_output(capsys) -> None:
    assert main(["local", "--cycles", "1", "--gradient", "manipulability"]) == 0
    text = capsys.readouterr().out
    assert "local drift" in text and "global drift" in text and "manipulability" in text


LIMIT_CYCLE_KEYS = {"found", "theta0", "s", "r", "multipliers", "stable", "closure", "elapsed_s"}


def test_local_reports_the_limit_cycle(capsys) -> None:
    out = run_json(capsys, "local", "--cycles", "1", "--gradient", "home")
    cycle = out["limit_cycle"]
    assert cycle.keys() >= LIMIT_CYCLE_KEYS and cycle["found"] and cycle["stable"]
    assert cycle["multipliers"][0] == pytest.approx(0.311387, abs=1e-5) and cycle["multipliers_imag"] == [0.0]
    assert cycle["closure"] < 1e-11 and cycle["elapsed_s"] > 0
    assert cycle["r"] == cycle["cost_velocity"] and len(cycle["theta0"]) == 3
    assert main(["local", "--cycles", "1", "--gradient", "home"]) == 0
    text = capsys.readouterr().out
    assert "limit cycle of eq. (18)" in text and "multipliers λ" in text and "0.311387" in text


def test_local_says_when_there_is_no_limit_cycle(capsys, monkeypatch: pytest.MonkeyPatch) -> None:
    from redundancy_lab.app import _commands_periodic
    from redundancy_lab.core import RedundancyError

    def none(*args, **kwargs):
        raise RedundancyError("the local scheme has no limit cycle here: test")

    monkeypatch.setattr(_commands_periodic, "local_limit_cycle", none)
    out = run_json(capsys, "local", "--cycles", "1")
    assert out["limit_cycle"] == {"found": False, "message": "the local scheme has no limit cycle here: test"}
    assert main(["local", "--cycles", "1"]) == 0
    assert "limit cycle of eq. (18): none found: the local scheme has no limit cycle here" in capsys.readouterr().out


def test_optimize_start_json_contract(capsys) -> None:
    out = run_json(capsys, "optimize-start")
    assert out.keys() >= OPTIMUM_KEYS
    assert out["homotopy_class"] == 0
    assert out["r"] < out["r_of_solution_at_given_start"] == pytest.approx(2.6339626, abs=1e-6)
    assert out["velocity_mismatch"] < 1e-9
    assert len(out["closure_errors"]) == 5 and out["closure_error_5"] == out["closure_errors"][-1] < 1e-7
    assert len(out["theta0"]) == 3 and len(out["mu_f"]) == 1
    assert -3.15 < out["s"] < 3.15


def test_optimize_start_all_classes(capsys) -> None:
    out = run_json(capsys, "optimize-start", "--all-classes")
    assert [c["homotopy_class"] for c in out["classes"]] == [-2, -1, 0, 1, 2]
    assert all(c.keys() >= OPTIMUM_KEYS for c in out["classes"])
    zero = out["classes"][2]
    alone = run_json(capsys, "optimize-start")  # the same optimum, to the direct solve's accuracy (the joint
    assert zero.keys() == alone.keys()  # scan skips the look-ahead brackets, so the seeds differ in the last digits)
    assert zero["homotopy_class"] == alone["homotopy_class"] == 0 and len(zero["minima"]) == len(alone["minima"])
    assert zero["r"] == pytest.approx(alone["r"], rel=1e-10)
    assert np.abs(np.subtract(zero["theta0"], alone["theta0"])).max() < 1e-8
    assert out["classes"][1]["r"] == pytest.approx(out["classes"][3]["r"], rel=1e-9)  # mirror classes
    assert main(["optimize-start", "--all-classes"]) == 0
    text = capsys.readouterr().out
    assert "5 classes in" in text and "161.3115212" in text


def test_optimize_start_kinetic_human_output(capsys) -> None:
    assert main(["optimize-start", "--cost", "kinetic"]) == 0
    text = capsys.readouterr().out
    assert "cost=kinetic" in text and "‖θ(5t₁) − θ₀*‖" in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["local", "--cycles", "0"], "--cycles must be between 1 and 1000, got 0"),
        (["local", "--home", "1,2,3"], "only used by the home criterion"),
        (["local", "--gradient", "home", "--home", "1,2"], "needs 3 values"),
        (["local", "--gradient", "manipulability", "--gain", "-1"], "gain"),
        (["optimize-start", "--steps", "3"], "--steps must be between 8 and 4096, got 3"),
        (["optimize-start", "--class", "9"], "no periodic solution of class 9"),
        (["optimize-start", "--radius", "5"], "leaves the workspace"),
        (["optimize-start", "--all-classes", "--class", "1"], "not allowed with argument --all-classes"),
    ],
)
def test_bad_input_exits_2(capsys, argv: list[str], message: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_optimize_start_with_four_links_lists_the_periodic_solutions_cheapest_first(capsys) -> None:
    out = run_json(capsys, "optimize-start", "--links", "3,2.5,2,1", "--theta1", "0.5,-0.5")
    rows = out["periodic"]
    assert rows and [row["r"] for row in rows] == sorted(row["r"] for row in rows)
    assert out["r"] == rows[0]["r"] < out["r_cheapest_at_given_start"]  # measured 1.3196 against 3.3371
    assert all(row["E"] < 1e-8 and row["velocity_mismatch"] < 1e-8 and len(row["mu_f"]) == 2 for row in rows)
    assert len(rows) + out["duplicates"] + len(out["failed"]) == out["seeds"]
    assert all(f["reason"] for f in out["failed"])


def test_optimize_start_with_four_links_refuses_a_class(capsys) -> None:
    assert main(["optimize-start", "--links", "3,2.5,2,1", "--theta1", "0.5,-0.5", "--class", "1"]) == 2
    assert "homotopy classes are defined for 3 links" in capsys.readouterr().err


def test_seeds_is_refused_with_three_links(capsys) -> None:
    assert main(["optimize-start", "--seeds", "3"]) == 2
    assert "--seeds is for 4 or more links" in capsys.readouterr().err


def test_optimize_start_json_lists_the_folds_of_its_scan(capsys) -> None:
    argv = ("optimize-start", "--cost", "kinetic", "--radius", "1.5", "--center", "5.5", "--class", "-1")
    out = run_json(capsys, *argv)
    folds = out["scan"]["folds"]
    assert [round(f["s"] + 2 * math.pi, 3) for f in folds] == [3.656, 3.554]  # into (−π, π] like the scan's s
    assert out["continuation_closes"] is True and out["continuation_failures"] == []
    assert len(out["minima"]) == 4 and out["minima"][0]["r"] == pytest.approx(124.4407357, abs=1e-6)
