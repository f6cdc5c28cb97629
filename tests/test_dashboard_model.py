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
from redundancy_lab.app.dashboard._export import csv_text
from redundancy_lab.app.dashboard._model import MAX_DEPTH, MAX_NUMBER_CHARS, check_inputs, check_search, inputs_to_dict
from redundancy_lab.core import RedundancyError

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


def test_trajectories_csv_quotes_labels_and_neutralises_formulas() -> None:
    t = np.linspace(0.0, 1.0, 3)
    theta = np.zeros((3, 3))
    sols = [
        Found(
            label=label,
            result=SimpleNamespace(mu_f=np.array([0.5])),
            homotopy_class=k,
            class_reason=None,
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
    doc["version"] = 3
    with pytest.raises(SessionFileError, match="reads versions 1, 2"):
        session_from_json(json.dumps(doc))
