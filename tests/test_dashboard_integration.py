"""The dashboard's features together: 4 links, obstacle discs with ρ and a potential, the Joint trajectories tab.

Each of them has its own tests (tests/test_dashboard_session.py); these run them in
combination, through the same layer: a real :class:`Session` on a real viser client,
GUI events sent over a plain websocket the way the page sends them.
"""

from __future__ import annotations

import csv
import io
import json
from typing import Any

import numpy as np
import pytest
from scipy.integrate import simpson

from redundancy_lab.app.dashboard import Session
from redundancy_lab.app.dashboard import _export as export
from redundancy_lab.app.dashboard import _trajectories as trajectories
from redundancy_lab.app.dashboard._discs import SHADING_THREE_ONLY
from redundancy_lab.core import potential_along

from .test_dashboard_session import Page, server, tab, wait_for

__all__ = ["server", "tab"]  # the fixtures (a viser server per module, a fresh tab per test), shared


def _obstacle_potential(session: Session, page: Page, rho: float) -> None:
    """Potential obstacles, ρ and one disc (the default one), as the page sets them."""
    c = session.ui.task.obstacles
    page.set_value(c.potential, "obstacles")
    page.set_value(c.rho, rho)
    page.set_value(c.add, True)


def _csv_rows(content: bytes) -> list[list[str]]:
    return list(csv.reader(io.StringIO(content.decode())))


def _check_cost_rate(session: Session, rho: float) -> Any:
    """The selected solution's p(t) in the tab: p_potential = ρ·g(θ(t)) ≠ 0, and ∫p dt = r."""
    state = session.engine.state
    sel = state.solution(state.selected)
    assert state.problem is not None and sel is not None
    traj = trajectories.joint_trajectory(state.problem, sel)
    g = potential_along(state.problem, sel.theta)
    assert float(np.max(np.abs(g))) > 0.0  # the potential is felt on this trajectory
    assert np.array_equal(traj.p_potential, rho * g)
    assert simpson(traj.p, x=traj.t) == pytest.approx(sel.result.shot.solution.r, rel=1e-3)
    return traj


def test_four_links_with_discs_put_the_potential_in_the_cost_and_say_the_shading_is_for_3_links(
    tab: tuple[Session, Page], monkeypatch: Any
) -> None:
    session, page = tab
    engine, ui = session.engine, session.ui
    page.set_value(ui.links.links, "4")
    wait_for(lambda: engine.state.catalog_nd is not None and session.settled(), 180)
    r_without = engine.state.catalog_nd.solutions[0].solution.r
    _obstacle_potential(session, page, 2.0)
    wait_for(lambda: engine.state.inputs.obstacles != () and engine.state.catalog_nd is not None and session.settled(), 300)
    state = engine.state
    assert state.problem is not None and state.problem.arm.n == 4 and state.error is None
    spec = state.problem.cost_spec
    assert spec.has_potential and spec.rho == 2.0 and spec.obstacles.tolist() == [[4.5, -1.5, 0.5]]
    assert state.catalog_nd.solutions[0].solution.r != r_without  # the catalog ranks by the cost with the potential
    assert SHADING_THREE_ONLY in state.notes
    assert "shading is for 3 links only" in ui.header.message.content
    assert session.ctx.figures["phase"].layout.meta["kind"] == "loops"
    # the Joint trajectories tab: four angles, p(t) with its potential part ρ·g
    wait_for(lambda: session.ctx.figures["joint_trajectories"].layout.meta["solutions"][0]["label"] == state.selected, 30)
    traj = _check_cost_rate(session, 2.0)
    assert traj.theta.shape[1] == 4
    sent: list[tuple[str, bytes]] = []
    monkeypatch.setattr(session.client, "send_file_download", lambda name, content, **kw: sent.append((name, content)))
    page.set_value(ui.export.motion.trajectories_csv, True)
    page.set_value(ui.export.motion.stroboscope_csv, True)
    wait_for(lambda: len(sent) == 2, 20)
    files = dict(sent)  # the two clicks are handled on their own threads: in either order
    assert set(files) == {f"joint_trajectories_{state.selected}.csv", f"stroboscope_{state.selected}.csv"}
    rows = _csv_rows(files[f"joint_trajectories_{state.selected}.csv"])
    sel = state.solution(state.selected)
    assert sel is not None and len(sel.solution.mu) == 2
    assert rows[0][:5] == ["label", "homotopy_class", "mu_f", "mu_f2", "t"]  # both components of μ_f, as in trajectories.csv
    assert rows[0][5:13] == [*(f"theta{i}" for i in range(1, 5)), *(f"theta_dot{i}" for i in range(1, 5))]
    mus = {(float(r[2]), float(r[3])) for r in rows[1:] if r[0] == state.selected}
    assert len(mus) == 1 and mus.pop() == pytest.approx(tuple(sel.solution.mu), rel=1e-11)  # 12 significant digits
    title = session.ctx.figures["joint_trajectories"].layout.title.text
    assert f"μ<sub>f</sub>=({sel.solution.mu[0]:.5g}, {sel.solution.mu[1]:.5g})" in title
    assert "class ?" not in title and "ranked by r" in title  # no homotopy class for 4 links
    assert "class ?" not in session.ctx.figures["stroboscope"].layout.title.text
    potential = [float(r[-1]) for r in rows[1:] if r[0] == state.selected]
    assert potential == pytest.approx(list(traj.p_potential), rel=1e-10, abs=1e-12) and max(map(abs, potential)) > 0
    strobe = _csv_rows(files[f"stroboscope_{state.selected}.csv"])
    assert strobe[0][-2:] == ["tip_x", "tip_y"] and len(strobe[0]) == 4 + 2 * 5  # base, 3 joints, tip
    for name, part in (("joint trajectories", "joint_trajectories"), ("motion (Fig. 7)", "stroboscope")):
        page.set_value(ui.export.figure, name)
        wait_for(lambda name=name: ui.export.figure.value == name, 10)
        before = len(sent)
        page.set_value(ui.export.figure_html, True)
        wait_for(lambda before=before: len(sent) == before + 1, 20)
        assert sent[-1][0] == f"{part}.html" and f'"solution":"{state.selected}"' in sent[-1][1].decode()


def test_three_links_with_the_obstacle_potential_give_p_potential_rho_g_on_the_trajectory(tab: tuple[Session, Page]) -> None:
    session, page = tab
    _obstacle_potential(session, page, 3.0)
    wait_for(lambda: session.engine.state.inputs.obstacles != () and session.settled(), 180)
    state = session.engine.state
    assert state.problem is not None and state.problem.cost_spec.has_potential
    wait_for(lambda: session.ctx.figures["joint_trajectories"].layout.meta["solutions"][0]["label"] == state.selected, 30)
    _check_cost_rate(session, 3.0)
    assert SHADING_THREE_ONLY not in state.notes
    assert session.ctx.figures["phase"].layout.meta["obstacle_shaded"] is not None


def test_kinetic_cost_with_the_manipulability_potential(tab: tuple[Session, Page]) -> None:
    session, page = tab
    page.set_value(session.ui.task.cost, "kinetic")
    page.set_value(session.ui.task.obstacles.potential, "manipulability")
    page.set_value(session.ui.task.obstacles.rho, -1.0)
    wait_for(lambda: session.engine.state.inputs.rho == -1.0 and session.engine.state.solutions != () and session.settled(), 180)
    state = session.engine.state
    assert state.problem is not None and state.problem.kinetic and state.problem.cost_spec.rho == -1.0
    wait_for(lambda: session.ctx.figures["joint_trajectories"].layout.meta["solutions"][0]["label"] == state.selected, 30)
    traj = _check_cost_rate(session, -1.0)
    sel = state.solution(state.selected)
    assert sel is not None
    motion = [0.5 * v @ state.problem.metric(q) @ v for q, v in zip(sel.theta, traj.theta_dot, strict=True)]
    assert np.allclose(traj.p_motion, motion, rtol=1e-12, atol=0.0)


def test_a_session_with_four_links_and_discs_saves_loads_and_goes_back_to_three_links(tab: tuple[Session, Page]) -> None:
    session, page = tab
    engine, ui = session.engine, session.ui
    page.set_value(ui.links.links, "4")
    wait_for(lambda: engine.state.catalog_nd is not None and session.settled(), 180)
    _obstacle_potential(session, page, 1.5)
    wait_for(lambda: engine.state.inputs.obstacles != () and engine.state.catalog_nd is not None and session.settled(), 300)
    doc = json.loads(export.session_bytes(engine.state))
    assert len(doc["inputs"]["lengths"]) == 4 and doc["inputs"]["obstacles"] == [[4.5, -1.5, 0.5]]
    assert doc["inputs"]["potential"] == "obstacles" and doc["inputs"]["rho"] == 1.5
    doc["inputs"]["obstacles"] = [[2.0, -3.0, 0.75]]
    doc["inputs"]["lengths"][3] = 1.05
    page.upload(ui.export.load, "four_discs.json", json.dumps(doc).encode())
    wait_for(lambda: engine.state.inputs.obstacles == ((2.0, -3.0, 0.75),) and engine.state.catalog_nd is not None, 300)
    wait_for(session.settled, 120)
    state = engine.state
    assert state.problem is not None and state.problem.arm.n == 4 and state.problem.arm.lengths[3] == 1.05
    assert state.problem.cost_spec.obstacles.tolist() == [[2.0, -3.0, 0.75]] and state.problem.cost_spec.rho == 1.5
    assert ui.links.links.value == "4" and ui.links.length4.value == 1.05
    assert session.obstacles.discs == [(2.0, -3.0, 0.75)] and ui.task.obstacles.potential.value == "obstacles"
    assert {f.label for f in state.solutions} >= {s["label"] for s in doc["solutions"][:1]}  # the saved label is kept
    # back to 3 links: the discs stay, in the cost, and the phase portrait is shaded again
    page.set_value(ui.links.links, "3")
    wait_for(lambda: engine.state.problem.arm.n == 3 and engine.state.solutions != () and session.settled(), 180)
    state = engine.state
    assert state.error is None and state.plane is None and state.sweep is not None
    assert state.problem.cost_spec.obstacles.tolist() == [[2.0, -3.0, 0.75]] and state.problem.cost_spec.rho == 1.5
    assert SHADING_THREE_ONLY not in state.notes
    meta = session.ctx.figures["phase"].layout.meta
    assert meta["kind"] != "loops" and meta["obstacle_grid"] == 121
    assert all(f.solution.homotopy_class.value is not None for f in state.solutions) and all(
        f.theta.shape[1] == 3 for f in state.solutions
    )


def test_a_disc_over_a_four_link_start_is_said_and_its_links_drawn_red(tab: tuple[Session, Page]) -> None:
    session, page = tab
    engine, ui = session.engine, session.ui
    c = ui.task.obstacles
    page.set_value(ui.links.links, "4")
    wait_for(lambda: engine.state.catalog_nd is not None and session.settled(), 180)
    page.set_value(c.add, True)  # potential none: the disc is drawn, not in the cost
    wait_for(lambda: engine.state.inputs.obstacles != () and engine.state.catalog_nd is not None and session.settled(), 180)
    page.set_value(c.x, 1.0)  # over link 1 at θ₁ = π/4
    page.set_value(c.y, 1.0)
    wait_for(lambda: engine.state.inputs.obstacles == ((1.0, 1.0, 0.5),) and engine.state.catalog_nd is not None, 180)
    wait_for(session.settled, 120)
    state = engine.state
    assert state.problem is not None and state.problem.arm.n == 4 and not state.problem.cost_spec.has_potential
    assert any("Disc 1 covers the start configuration (link 1 inside it)" in n for n in state.notes), state.notes
    assert any("not in the cost (potential none)" in n for n in state.notes) and SHADING_THREE_ONLY in state.notes
    wait_for(lambda: session.obstacles.red_pieces["arm"] >= 1, 10)
