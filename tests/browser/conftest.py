"""Fixtures for the dashboard in a real headless Chromium (Debian's, through Playwright).

The dashboard runs in this process on port 0 (the real port is read back), so the
tests can look at its sessions too. Every test here is marked ``browser``;
``pytest -m "not browser"`` leaves them out.

Helpers drive viser's controls the way a user does: a slider through its number
box (arrow keys would also rotate the camera), a button by its text.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from .helpers import open_dashboard

CHROMIUM = os.environ.get("REDUNDANCY_LAB_CHROMIUM", "/usr/bin/chromium")
"""The browser binary (Playwright's own download cannot work on these machines)."""
VIEWPORT = {"width": 1280, "height": 800}
"""Page size of every test."""


def pytest_configure(config: pytest.Config) -> None:
    # A render racing a tab's disconnect queues one last message; viser warns and drops it (harmless).
    config.addinivalue_line("filterwarnings", "ignore:Queued a .* on a closed connection:UserWarning")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = Path(__file__).parent
    for item in items:
        if here in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.browser)


@pytest.fixture(scope="session")
def dashboard() -> Iterator[Any]:
    """The dashboard server, started in-process on a free port."""
    from redundancy_lab.app.dashboard import WARMUP, start

    dash = start(host="127.0.0.1", port=0)
    assert WARMUP.wait(120), "the solver did not compile within 120 s"
    yield dash
    dash.stop()


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    """One headless Chromium for the whole session."""
    if not Path(CHROMIUM).exists():
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-dev-shm-usage"])
        yield b
        b.close()


@pytest.fixture()
def page(browser: Any, dashboard: Any) -> Iterator[Any]:
    """A fresh tab on the dashboard, loaded until E(μ) shows a valid result."""
    context = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    pg = context.new_page()
    open_dashboard(pg, dashboard.url)
    yield pg
    context.close()
