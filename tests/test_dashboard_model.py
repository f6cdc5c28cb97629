"""What a session loads and exports, without a solver run: bounds, escaping, CSV quoting.

The loader must refuse every bad file with a :class:`SessionFileError` whose
message says why (sizes, nesting, numbers, types), never another exception; a
property-based test drives it with generated junk. Markdown built from data must
render the data literally; CSV text cells are quoted and cannot start a formula.
"""

from __future__ import annotations

import csv
import io
import json
import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from redundancy_lab.app.dashboard import (
    BOUNDS,
    Found,
    Inputs,
    SearchParams,
    SessionFileError,
    escape_markdown,
    session_from_json,
    sweep_csv,
    trajectories_csv,
)
from redundancy_lab.app.dashboard._discs import cost_arguments, inside_pieces
from redundancy_lab.app.dashboard._export import csv_text
from redundancy_lab.app.dashboard._model import MAX_DEPTH, MAX_NUMBER_CHARS, check_inputs, check_search, inputs_to_dict
from redundancy_lab.core import HomotopyClass, PeriodicSolution, RedundancyError

HEAD = '{"format": "redundancy-lab-session", "version": 1, '


def valid_doc(**inputs: Any) -> dict[str, Any]:
    return {
        "format": "redundancy-lab-session",
        "version": 1,
        "inputs": {**inputs_to_dict(Inputs()), **inputs},
        "search": {"mu0": 0.0, "sigma": 0.5, "method": "paper", "tol": 1e-8, "max_iter": 200},
        "solutions": [{"label": "S1", "mu_f": [-0.0345]}],
        "selected": "S1",
    }


# Bounds, each said in its message. ----------------------------------------------------


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (HEAD + '"inputs": ' + "[" * 100_000 + "]" * 100_000 + "}", f"100,001 deep; a session file may nest at most {MAX_DEPTH}"),
        (HEAD + '"inputs": {"radius": 1' + "0" * 5000 + ', "center": 6}}', f"5,001 characters; at most {MAX_NUMBER_CHARS}"),
        (HEAD + '"inputs": {"radius": 1.' + "1" * 400 + ', "center": 6}}', f"402 characters; at most {MAX_NUMBER_CHARS}"),
        (HEAD + '"inputs": {"radius": NaN, "center": 6}}', "NaN, which is not a finite number"),
        (HEAD + '"inputs": {"radius": -Infinity, "center": 6}}', "-Infinity, which is not a finite number"),
        (
            HEAD + '"inputs": {"radius": 1, "center": 6, "samples": 99999999}}',
            "inputs.samples must be an integer in [101, 4,001]",
        ),
        (HEAD + '"inputs": {"radius": 1, "center": 6, "samples": 20001}}', "[101, 4,001], got 20001"),
        (HEAD + '"inputs": {"radius": 1, "center": 6}, "search": {"max_iter": 10000}}', "[1, 5,000], got 10000"),
        (HEAD + '"inputs": {"radius": 1, "center": 6, "cost": ["velocity"]}}', "inputs.cost must be one of"),
        (HEAD + '"inputs": {"radius": 1, "center": 6}, "solutions": [{"label": "a\\u0000b", "mu_f": [0]}]}', "printable text"),
        (HEAD + '"inputs": {"radius": 1, "center": 6}, "solutions": [{"label": "\\ud800", "mu_f": [0]}]}', "printable text"),
        (HEAD + '"inputs": {"radius": 1e400, "center": 6}}', "must be finite"),
        ("[" * 50 + "]" * 50, "nest at most"),
    ],
    ids=[
        "deep",
        "long-int",
        "long-float",
        "nan",
        "infinity",
        "samples-huge",
        "samples-old-limit",
        "max-iter",
        "cost-list",
        "label-control",
        "label-surrogate",
        "overflow",
        "deep-top",
    ],
)
def test_bad_files_are_refused_with_their_bound(text: str, message: str) -> None:
    with pytest.raises(SessionFileError) as info:
        session_from_json(text.encode())
    assert message in str(info.value)


def test_the_loader_accepts_what_the_controls_can_make() -> None:
    lo, hi = BOUNDS["samples"]
    for samples in (lo, 1001, hi):
        loaded = session_from_json(json.dumps(valid_doc(samples=samples)))
        assert loaded.inputs.samples == samples


def test_typed_inputs_beyond_the_controls_bounds_are_refused_with_the_bound() -> None:
    with pytest.raises(RedundancyError, match=r"sweep samples = 99,999,999 is outside \[101, 4001\]"):
        check_inputs(Inputs(samples=99_999_999))
    with pytest.raises(RedundancyError, match=r"R = 1308 is outside \[0.05, 4\]"):
        check_inputs(Inputs(radius=1308.0))
    with pytest.raises(RedundancyError, match="an integer of 309 digits"):
        check_inputs(Inputs(samples=10**308))
    with pytest.raises(RedundancyError, match="max iterations"):
        check_search(SearchParams(max_iter=0))
    check_inputs(Inputs())
    check_search(SearchParams())


# Property: junk in, SessionFileError out. ---------------------------------------------

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**60), max_value=10**60)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=40),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=10), inner, max_size=5),
    max_leaves=30,
)
"""Any JSON value."""
fields = st.sampled_from(
    ["radius", "center", "lengths", "masses", "cost", "start", "samples", "mode", "theta1", "elbow", "s", "theta0"]
)


@st.composite
def session_like(draw: st.DrawFn) -> dict[str, Any]:
    """A session file with some fields replaced by junk (so the loader gets past its first checks)."""
    doc = valid_doc()
    for _ in range(draw(st.integers(1, 4))):
        where = draw(st.sampled_from(["inputs", "start", "search", "solutions", "top"]))
        value = draw(json_values)
        inputs = doc["inputs"] if isinstance(doc["inputs"], dict) else {}
        start = inputs["start"] if isinstance(inputs.get("start"), dict) else {}
        search = doc["search"] if isinstance(doc["search"], dict) else {}
        if where == "inputs":
            inputs[draw(fields)] = value
        elif where == "start":
            start[draw(st.sampled_from(["mode", "theta1", "elbow", "s", "theta0"]))] = value
        elif where == "search":
            search[draw(st.sampled_from(["mu0", "sigma", "method", "tol", "max_iter"]))] = value
        elif where == "solutions":
            doc["solutions"] = [value] if draw(st.booleans()) else [{"label": value, "mu_f": [value]}]
        else:
            doc[draw(st.sampled_from(["inputs", "search", "solutions", "selected", "version"]))] = value
    return doc


def deep(depth: int, leaf: str) -> str:
    return "[" * depth + leaf + "]" * depth


raw_texts = st.one_of(
    st.binary(max_size=200),
    st.text(max_size=200).map(str.encode),
    json_values.map(lambda v: json.dumps(v).encode()),
    st.integers(1, 3000).map(lambda n: (HEAD + '"inputs": ' + deep(n, "1") + "}").encode()),
    st.integers(1, 6000).map(lambda n: (HEAD + '"inputs": {"radius": ' + "9" * n + ', "center": 6}}').encode()),
    st.integers(1, 500).map(lambda n: (HEAD + '"inputs": {"radius": 0.' + "3" * n + 'e5, "center": 6}}').encode()),
)


def _load_or_message(content: bytes) -> None:
    try:
        session_from_json(content)
    except SessionFileError as exc:
        assert str(exc), "a refusal must say why"


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw_texts)
def test_junk_bytes_give_a_message_never_another_exception(content: bytes) -> None:
    _load_or_message(content)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(session_like())
def test_junk_fields_give_a_message_never_another_exception(doc: dict[str, Any]) -> None:
    _load_or_message(json.dumps(doc, allow_nan=False).encode())


# Escaping. ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "<img src=x onerror=alert(1)>",
        "<style>*{color:red}</style>",
        '<iframe srcdoc="<script>alert(1)</script>"></iframe>',
        "<svg onload=alert(1)>",
        "[x](javascript:alert(1))",
        "![x](http://example.com/a.png)",
        "**bold** _it_ `code` $x$ | a | b |",
        "line\n# heading\n\n    code",
    ],
)
def test_escaped_text_has_no_tag_and_no_markdown_syntax_left(text: str) -> None:
    out = escape_markdown(text)
    assert "<" not in out and ">" not in out and '"' not in out and "\n" not in out
    unescaped = [c for i, c in enumerate(out) if c in "[]()*_`$|#!" and (i == 0 or out[i - 1] != "\\")]
    assert unescaped == []


def test_escaping_keeps_the_text() -> None:
    assert escape_markdown("S1") == "S1"
    assert escape_markdown("μ_f = 4.88 (converged)") == "μ\\_f \\= 4\\.88 \\(converged\\)"
    assert escape_markdown("a & b") == "a &amp; b"


# CSV. --------------------------------------------------------------------------------


@pytest.mark.parametrize("label", ['=HYPERLINK("http://x","y")', "+1", "-1+2", "@SUM(A1)", "a,b", 'say "hi"'])
def test_csv_text_cells_are_quoted_and_cannot_start_a_formula(label: str) -> None:
    cell = csv_text(label)
    (parsed,) = next(csv.reader(io.StringIO(cell)))
    assert cell.startswith('"') and cell.endswith('"')
    assert parsed.lstrip("'") == label
    assert not parsed.startswith(("=", "+", "-", "@"))


def test_sweep_csv_quotes_the_failure_reason_and_keeps_the_columns() -> None:
    mu = np.array([0.0, 1.0])
    text = sweep_csv(mu, np.array([0.1, math.nan]), np.array([1.0, 2.0]), [None, "=cmd|' /C calc'!A0, bad"], mu, mu)
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == ["mu", "E", "r", "velocity_mismatch", "min_singular_value", "failure"]
    assert all(len(r) == 6 for r in rows)
    assert rows[2][1] == "" and rows[2][5] == "'=cmd|' /C calc'!A0, bad"


def _solution(mu: list[float], klass: int | None, reason: str | None) -> PeriodicSolution:
    """A stand-in solution record with μ and a class (the CSV reads nothing else)."""
    hc = HomotopyClass(klass, reason, float(klass) if klass is not None else math.nan, 0.0, 0)
    return PeriodicSolution(np.array(mu), np.zeros(len(mu) + 2), 0.0, 0.0, 0.0, 1.0, hc)


def test_trajectories_csv_quotes_labels_and_neutralises_formulas() -> None:
    t = np.linspace(0.0, 1.0, 3)
    theta = np.zeros((3, 3))
    sols = [
        Found(
            label=label,
            solution=_solution([0.5], k, None if k is not None else "the loop does not close"),
            result=SimpleNamespace(mu_f=np.array([0.5])),
            t=t,
            theta=theta,
            origin="test",
        )  # type: ignore[arg-type]
        for label, k in (('=HYPERLINK("http://x")', 0), ("a,b", None))
    ]
    rows = list(csv.reader(io.StringIO(trajectories_csv(sols))))
    assert rows[0] == ["label", "homotopy_class", "mu_f", "t", "theta1", "theta2", "theta3"]
    assert len(rows) == 1 + 2 * 3 and all(len(r) == 7 for r in rows)
    assert rows[1][:3] == ['\'=HYPERLINK("http://x")', "0", "0.5"]
    assert rows[4][:2] == ["a,b", ""]


# 4 links: inputs, μ as an array of n − 2 in the session, the μ-plane. ----------------


FOUR = Inputs(lengths=(3.0, 2.5, 2.0, 1.0), masses=(1.0, 1.0, 1.0, 1.0))


def test_a_four_link_session_stores_mu_as_arrays_and_loads_back() -> None:
    from redundancy_lab.app.dashboard._model import search_to_dict

    params = SearchParams(mu0=1.5, mu0_rest=(-2.25,))
    assert search_to_dict(params)["mu0"] == [1.5, -2.25]  # shape (n − 2,)
    assert search_to_dict(SearchParams(mu0=1.5))["mu0"] == 1.5  # 3 links: as before
    doc = {
        "format": "redundancy-lab-session",
        "version": 1,
        "inputs": inputs_to_dict(FOUR),
        "search": search_to_dict(params),
        "solutions": [{"label": "S4", "mu_f": [-0.4427, 0.0141]}],
        "selected": "S4",
    }
    loaded = session_from_json(json.dumps(doc))
    assert loaded.inputs == FOUR and loaded.inputs.start.theta2 == -0.8
    assert loaded.search.mu0 == 1.5 and loaded.search.mu0_rest == (-2.25,)
    assert loaded.solutions == (("S4", (-0.4427, 0.0141)),)
    doc["solutions"] = [{"label": "S4", "mu_f": [-0.4427]}]
    with pytest.raises(SessionFileError, match="list of 2 numbers"):
        session_from_json(json.dumps(doc))


def test_old_three_link_files_still_load() -> None:
    doc = valid_doc()
    del doc["inputs"]["start"]["theta2"]  # written before 4 links existed
    loaded = session_from_json(json.dumps(doc))
    assert loaded.search.mu0 == 0.0 and loaded.search.mu0_rest == () and loaded.solutions == (("S1", -0.0345),)
    doc["search"]["mu0"] = [0.25]  # an array of shape (1,) for 3 links
    assert session_from_json(json.dumps(doc)).search.mu0 == 0.25


# Obstacles: the potential, ρ and the discs are session inputs. -------------------------


def test_the_potential_rho_and_discs_round_trip_through_the_session_file() -> None:
    inputs = Inputs(potential="obstacles", rho=2.5, obstacles=((3.0, -2.0, 0.5), (-1.25, 4.0, 1.0)))
    loaded = session_from_json(json.dumps(valid_doc(**inputs_to_dict(inputs))))
    assert loaded.inputs == inputs
    old = valid_doc()  # a file written before the discs existed loads with none
    for key in ("potential", "rho", "obstacles"):
        old["inputs"].pop(key)
    assert session_from_json(json.dumps(old)).inputs == Inputs()


@pytest.mark.parametrize(
    ("inputs", "message"),
    [
        ({"lengths": [3, 2.5, 2, 1, 1]}, "list of 3 or 4 numbers"),
        ({"lengths": [3, 2.5, 2, 1], "masses": [1, 1, 1]}, "list of 4 numbers"),
        ({"lengths": [3, 2.5, 2, 1], "masses": [1, 1, 1, 1e9]}, "outside"),
    ],
)
def test_four_link_inputs_are_validated(inputs: dict[str, Any], message: str) -> None:
    with pytest.raises(SessionFileError, match=message):
        session_from_json(json.dumps(valid_doc(**inputs)))


def test_four_link_inputs_outside_the_bounds_are_refused() -> None:
    import dataclasses

    check_inputs(FOUR)
    with pytest.raises(RedundancyError, match=r"l4 = 20 is outside \[0.05, 10\]"):
        check_inputs(dataclasses.replace(FOUR, lengths=(3.0, 2.5, 2.0, 20.0)))
    with pytest.raises(RedundancyError, match="3 or 4 links with one mass each"):
        check_inputs(dataclasses.replace(FOUR, masses=(1.0, 1.0, 1.0)))
    with pytest.raises(RedundancyError, match="μ₀,2"):
        check_search(SearchParams(mu0_rest=(1e7,)))


def test_the_coarse_plane_is_the_catalog_grid_shot() -> None:
    from redundancy_lab.app.dashboard import _four_link as four_link
    from redundancy_lab.core import catalog_grid, shoot_many

    problem, notes = four_link.build_problem(FOUR)
    assert notes == () and problem.arm.n == 4 and problem.n_mu == 2
    assert problem.theta0[0] == pytest.approx(math.pi / 4) and problem.theta0[1] == pytest.approx(-0.8)
    plane = four_link.coarse_plane(problem, samples=7)
    box, axes, seeds = catalog_grid(problem, samples=7)
    mm = problem.manipulability
    assert np.allclose(box, [[-mm, mm], [-mm, mm]]) and np.allclose(plane.mu1, axes[0]) and np.allclose(plane.mu2, axes[1])
    shots = shoot_many(problem, seeds)
    assert plane.E.shape == (7, 7) and np.allclose(plane.E.reshape(-1), shots.E) and np.allclose(plane.r.reshape(-1), shots.r)
    assert seeds[8].tolist() == [axes[0][1], axes[1][1]]  # E[i, j] is at (μ₁[i], μ₂[j])
    rows = list(csv.reader(io.StringIO(four_link.plane_csv(plane))))
    assert rows[0] == ["mu1", "mu2", "E", "r"] and len(rows) == 1 + 49
    assert float(rows[9][0]) == pytest.approx(axes[0][1]) and float(rows[9][2]) == pytest.approx(shots.E[8])
    with pytest.raises(RedundancyError, match="n ≥ 4 links"):
        catalog_grid(_three_link_problem())
    assert four_link.mu0_of(SearchParams(mu0=1.0, mu0_rest=(2.0,)), 2) == (1.0, 2.0)
    assert four_link.mu0_of(SearchParams(mu0=1.0), 2) == (1.0, 0.0)


def _three_link_problem() -> Any:
    from redundancy_lab.app.dashboard import build_problem

    return build_problem(Inputs())[0]


def test_a_non_theta1_start_becomes_theta1_theta2_for_four_links_with_a_note() -> None:
    import dataclasses

    from redundancy_lab.app.dashboard import Start
    from redundancy_lab.app.dashboard import _four_link as four_link

    problem, notes = four_link.build_problem(dataclasses.replace(FOUR, start=Start(mode="fiber", s=0.3)))
    assert problem.theta0[:2] == pytest.approx((math.pi / 4, -0.8)) and "θ₁, θ₂ and the elbow" in notes[0]


def test_trajectories_csv_of_four_links_has_both_mu_components_and_four_angles() -> None:
    t = np.linspace(0.0, 1.0, 3)
    sol = Found(
        label="S1",
        solution=_solution([0.5, -1.5], None, "not for 4 links"),
        result=SimpleNamespace(mu_f=np.array([0.5, -1.5])),  # type: ignore[arg-type]
        t=t,
        theta=np.arange(12.0).reshape(3, 4),
        origin="test",
    )
    rows = list(csv.reader(io.StringIO(trajectories_csv([sol]))))
    assert rows[0] == ["label", "homotopy_class", "mu_f", "mu_f2", "t", "theta1", "theta2", "theta3", "theta4"]
    assert rows[2] == ["S1", "", "0.5", "-1.5", "0.5", "4", "5", "6", "7"]


@pytest.mark.parametrize(
    ("inputs", "message"),
    [
        ({"potential": "gravity"}, "inputs.potential must be one of none, manipulability, obstacles"),
        ({"rho": 1e9}, "inputs.rho = 1e+09 is outside [-100, 100]"),
        ({"rho": "1"}, "inputs.rho must be a number"),
        ({"obstacles": [[3, 2, 0]]}, "inputs.obstacles[0][2] (radius) = 0 is outside [0.05, 4]"),
        ({"obstacles": [[3, 2, 1e6]]}, "inputs.obstacles[0][2] (radius) = 1e+06 is outside [0.05, 4]"),
        ({"obstacles": [[3, 2, 0.5], [30, 2, 0.5]]}, "inputs.obstacles[1][0] (x) = 30 is outside [-12, 12]"),
        ({"obstacles": [[3, "NaN", 0.5]]}, "inputs.obstacles[0][1] (y) must be a number"),
        ({"obstacles": [[3, 2]]}, "inputs.obstacles[0] must be a disc [x, y, radius]"),
        ({"obstacles": {"x": 3}}, "inputs.obstacles must be a list"),
        ({"obstacles": [[1, 1, 0.5]] * 33}, "inputs.obstacles has 33 discs; at most 32 are allowed"),
    ],
    ids=["potential", "rho-huge", "rho-text", "radius-0", "radius-huge", "x-far", "y-text", "pair", "object", "33-discs"],
)
def test_bad_discs_and_rho_in_a_file_are_refused_with_their_bound(inputs: dict[str, Any], message: str) -> None:
    with pytest.raises(SessionFileError) as info:
        session_from_json(json.dumps(valid_doc(**inputs)))
    assert message in str(info.value)


def test_a_nan_disc_in_a_file_is_refused() -> None:
    text = json.dumps(valid_doc()).replace('"obstacles": []', '"obstacles": [[3, NaN, 0.5]]')
    with pytest.raises(SessionFileError, match="NaN, which is not a finite number"):
        session_from_json(text)


@pytest.mark.parametrize(
    ("inputs", "message"),
    [
        (Inputs(obstacles=((3.0, 2.0, 0.0),)), r"disc 1: radius = 0 is outside \[0.05, 4\]"),
        (Inputs(obstacles=((3.0, 2.0, 0.5), (3.0, 2.0, 1e3))), r"disc 2: radius = 1000 is outside \[0.05, 4\]"),
        (Inputs(obstacles=((math.nan, 2.0, 0.5),)), r"disc 1: x = nan is outside \[-12, 12\]"),
        (Inputs(obstacles=((1.0, 1.0, 0.5),) * 33), "33 discs: at most 32 obstacles are allowed"),
        (Inputs(potential="obstacles", rho=1e6), r"ρ = 1e\+06 is outside \[-100, 100\]"),
        (Inputs(potential="obstacles", rho=math.inf), r"ρ = inf is outside"),
        (Inputs(potential="magnetic"), "potential must be one of"),
    ],
    ids=["radius-0", "radius-huge", "nan", "33-discs", "rho-huge", "rho-inf", "potential"],
)
def test_typed_discs_and_rho_beyond_their_bounds_are_refused(inputs: Inputs, message: str) -> None:
    with pytest.raises(RedundancyError, match=message):
        check_inputs(inputs)


def test_the_cost_takes_rho_only_with_a_potential_and_the_discs_only_with_the_obstacle_potential() -> None:
    discs = ((3.0, 2.0, 0.5),)
    assert cost_arguments(Inputs(rho=5.0, obstacles=discs)) == {}
    assert cost_arguments(Inputs(potential="manipulability", rho=-1.0, obstacles=discs)) == {
        "rho": -1.0,
        "potential": "manipulability",
    }
    assert cost_arguments(Inputs(potential="obstacles", rho=2.0)) == {}  # no disc yet: g = 0 (the panel says so)
    assert cost_arguments(Inputs(potential="obstacles", rho=2.0, obstacles=discs)) == {
        "rho": 2.0,
        "potential": "obstacles",
        "obstacles": [[3.0, 2.0, 0.5]],
    }


def test_the_parts_of_links_inside_a_disc_end_on_its_rim_or_at_a_joint() -> None:
    joints = np.array([[[0.0, 0.0], [3.0, 0.0], [3.0, 2.0]], [[0.0, 0.0], [0.0, 3.0], [2.0, 3.0]]])
    discs = [(1.5, 0.0, 0.5), (3.0, 2.0, 0.4), (-5.0, -5.0, 1.0)]
    pieces = inside_pieces(joints, discs)
    assert len(pieces) == 2  # pose 0: link 1 through disc 1, link 2 ends inside disc 2; pose 1 misses all
    got = sorted(tuple(np.round(p.ravel(), 12)) for p in pieces)
    assert got == [(1.0, 0.0, 2.0, 0.0), (3.0, 1.6, 3.0, 2.0)]
    assert inside_pieces(joints, []) == []


def test_the_phase_portrait_shades_the_obstacle_map_and_says_what_it_means() -> None:
    from redundancy_lab.app import figures
    from redundancy_lab.app.dashboard._discs import SHADING_DEFINITION, shading_of
    from redundancy_lab.app.dashboard._engine import build_problem

    inputs = Inputs(potential="obstacles", rho=1.0, obstacles=((4.0, -2.5, 0.8),))
    problem, _, _ = build_problem(inputs)
    shading = shading_of(problem, inputs)
    assert shading is not None
    axis, hit, words = shading
    assert hit.shape == (axis.size, axis.size) and 0 < np.count_nonzero(hit) < hit.size
    fig = figures.phase_figure(problem, (), shading=shading)
    heat = [t for t in fig.data if t.type == "heatmap"]
    assert len(heat) == 1 and fig.data[0] is heat[0]  # drawn under everything else
    z = np.array(heat[0].z, dtype=float)
    assert np.array_equal(~np.isnan(z), hit)  # exactly the hits, indexed [θ₂, θ₃] (y, x)
    assert SHADING_DEFINITION in heat[0].hovertemplate
    note = next(a for a in fig.layout.annotations if a.name == "obstacle shading")
    assert note.hovertext == words and "hits an obstacle" in note.text
    assert fig.layout.meta["obstacle_shaded"] == int(np.count_nonzero(hit))
    assert shading_of(problem, Inputs()) is None  # no discs: no map


# Session versions: each solution's own task (version 2), version 1 still read. -----------------


def test_a_version_1_file_is_read_and_its_solutions_have_no_task() -> None:
    loaded = session_from_json(json.dumps(valid_doc()))
    assert [lbl for lbl, _ in loaded.solutions] == ["S1"] and loaded.tasks == (None,)


def test_a_version_2_file_gives_each_solution_its_task() -> None:
    doc = valid_doc(radius=1.1)
    doc["version"] = 2
    own = inputs_to_dict(Inputs(radius=1.0, center=6.0))
    doc["solutions"] = [{"label": "S1", "mu_f": [-0.0345], "task": own}, {"label": "S2", "mu_f": [4.88]}]
    loaded = session_from_json(json.dumps(doc))
    assert loaded.inputs.radius == 1.1
    assert loaded.tasks == (Inputs(radius=1.0, center=6.0), None)


def test_a_solutions_task_is_checked_like_the_inputs() -> None:
    doc = valid_doc()
    doc["version"] = 2
    doc["solutions"] = [{"label": "S1", "mu_f": [0.0], "task": {**inputs_to_dict(Inputs()), "radius": "big"}}]
    with pytest.raises(SessionFileError, match=r"solutions\[0\]\.task: inputs\.radius must be a number"):
        session_from_json(json.dumps(doc))


def test_an_unknown_version_names_the_versions_read() -> None:
    doc = valid_doc()
    doc["version"] = 4
    with pytest.raises(SessionFileError, match="reads versions 1, 2, 3"):
        session_from_json(json.dumps(doc))
