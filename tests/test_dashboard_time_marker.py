"""The time marker of the tab "Joint trajectories" and its deferred redraws, on a real session over viser's websocket.

The vertical line at the playback time t in each row of θᵢ(t), θ̇ᵢ(t), p(t) follows the
Playback folder's t slider and the animation by moving only its shapes on the figure
already drawn (:func:`~redundancy_lab.app.dashboard._trajectories.move_time_marker`):
the traces stay the same objects and the part is not re-rendered, and what the page
is sent carries the line at the new t. And the figures that wait while a job recomputes
their solutions (the tab's two, the phase portrait's new obstacle map) show the job's
final state once it ends. (Fixtures from ``test_dashboard_session``.)
"""

from __future__ import annotations

import json
import time
from typing import Any

from redundancy_lab.app.dashboard import Session
from redundancy_lab.app.dashboard._trajectories import MARKER, MARKER_INTERVAL_S, TRAJECTORIES_PART, marker_time

from .test_dashboard_session import Page, server, tab, wait_for

__all__ = ["server", "tab"]  # the fixtures this module uses


def _figure(session: Session) -> Any:
    return session.ctx.figures[TRAJECTORIES_PART]


def _sent_marker(session: Session) -> list[tuple[str, str, float, float]]:
    """The marker lines in the figure JSON the page was sent: (xref, yref, x0, x1)."""
    sent = json.loads(session.ui.plots.motion.trajectories._plotly_json_str)
    return [(s["xref"], s["yref"], s["x0"], s["x1"]) for s in sent["layout"].get("shapes", []) if s.get("name") == MARKER]


def _shown(session: Session) -> bool:
    fig = session.ctx.figures.get(TRAJECTORIES_PART)
    return fig is not None and bool(fig.layout.meta.get("solutions")) and fig.layout.meta.get("time") is not None


def test_the_marker_follows_the_t_slider_and_playback_without_redrawing_the_traces(tab: tuple[Session, Page]) -> None:
    session, page = tab
    wait_for(lambda: _shown(session) and session.settled(), 60)
    fig = _figure(session)
    traces = fig.data
    renders = session.renders.get(TRAJECTORIES_PART, 0)
    assert fig.layout.meta["time"] == marker_time(fig, session.playback.time)  # drawn with the marker at t

    page.set_value(session.ui.playback.time, 0.37)  # the t slider, as the page sends it
    wait_for(lambda: _sent_marker(session) == [(f"x{r}", f"y{r} domain", 0.37, 0.37) for r in ("", "2", "3")], 10)
    assert _figure(session) is fig and fig.layout.meta["time"] == 0.37
    assert all(a is b for a, b in zip(fig.data, traces, strict=True))  # the traces were not rebuilt
    assert session.renders.get(TRAJECTORIES_PART, 0) == renders  # nor the part rendered again

    page.set_value(session.ui.playback.play, True)  # play: the marker moves with t
    seen: set[float] = set()
    tic = time.monotonic()
    while (time.monotonic() - tic < 2.0 or len(seen) < 4) and time.monotonic() - tic < 30.0:
        seen.add(float(_sent_marker(session)[0][2]))
        time.sleep(0.02)
    elapsed = time.monotonic() - tic
    page.set_value(session.ui.playback.play, True)  # pause
    wait_for(lambda: not session.playback.playing, 5)
    assert len(seen) >= 4, seen  # it moved (speed 0.25 periods/s: ~0.5 of the period in 2 s, on an idle machine)
    assert len(seen) <= elapsed / MARKER_INTERVAL_S + 3, (seen, elapsed)  # at most one move per interval
    # the last move is drawn and sent: the page gets it with the throttle's trailing call, after the figure's meta
    # (a CI run read the send between the two)
    wait_for(
        lambda: (
            fig.layout.meta["time"] == marker_time(fig, session.playback.time)
            and _sent_marker(session)[0][2] == fig.layout.meta["time"]
        ),
        5,
    )
    assert _sent_marker(session)[0][2] == fig.layout.meta["time"] == marker_time(fig, session.playback.time)
    assert _figure(session) is fig and all(a is b for a, b in zip(fig.data, traces, strict=True))
    assert session.renders.get(TRAJECTORIES_PART, 0) == renders


def test_after_a_dragged_disc_the_trajectories_and_the_phase_portrait_show_the_final_state(tab: tuple[Session, Page]) -> None:
    """The joint trajectories and the stroboscope wait while a job recomputes the solutions they show,
    and the phase portrait waits for the followed solutions before a new obstacle map: once the job
    ends, all of them show its final state (nothing is left stale)."""
    from .test_dashboard_session import drag

    session, page = tab
    c = session.ui.task.obstacles
    page.set_value(c.potential, "obstacles")
    page.set_value(c.rho, 1.0)
    page.set_value(c.add, True)
    wait_for(lambda: session.engine.state.inputs.obstacles != () and session.settled(), 120)
    drag(page, session, 0, [(4.5 - 0.05 * k, -1.5 - 0.02 * k) for k in range(1, 6)])
    wait_for(lambda: session.engine.state.inputs.samples == 1001 and session.settled(), 120)
    time.sleep(0.5)  # the last trailing renders
    state = session.engine.state
    disc = [list(state.inputs.obstacles[0])]
    assert abs(disc[0][0] - 4.25) < 1e-9 and abs(disc[0][1] + 1.6) < 1e-9  # where the drag ended
    phase = session.ctx.figures["phase"].layout.meta
    assert phase["obstacles"] == disc and phase["request"] == state.request
    assert phase["obstacle_shaded"] is not None  # with its map
    sel = state.solution(state.selected)
    assert sel is not None
    traj = _figure(session)
    assert traj.layout.meta["request"] == state.request and traj.layout.meta["obstacles"] == disc
    drawn = [list(t.y) for t in traj.data if t.meta and t.meta.get("solution") == sel.label and t.meta["quantity"] == "theta"]
    assert drawn == [list(sel.theta[:, j]) for j in range(3)]  # the final solution's θ(t)
    strobe = session.ctx.figures["stroboscope"].layout.meta
    assert strobe["request"] == state.request and strobe["obstacles"] == disc
