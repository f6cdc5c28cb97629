"""Crafted session files, loaded through the real upload button, run nothing and inject nothing.

viser's markdown renders raw HTML, so every text the dashboard shows from a file
(its name, the loader's message quoting a field, solution labels in the Solutions
table and in the messages) must arrive as text. Each test loads hostile files and
checks: no dialog fired, no element of the payloads exists in the page, and the
text is shown literally.
"""

from __future__ import annotations

import json
from typing import Any

from .helpers import open_folder, wait_meta

PAYLOADS = (
    "<img src=x onerror=alert(1)>",
    "<style>*{color:red}</style>",
    "<svg onload=alert(2)>",
    '<iframe srcdoc="<img src=x onerror=alert(3)>"></iframe>',
    "[x](javascript:alert(4))",
    "![y](javascript:alert(5))",
)
"""Markup that runs script, restyles the page or forms a link when rendered as HTML or markdown."""
INJECTED = """() => ({
    img: document.querySelectorAll('img[src="x"]').length,
    svg: document.querySelectorAll('svg[onload]').length,
    iframe: document.querySelectorAll('iframe').length,
    style: [...document.querySelectorAll('style')].filter((e) => e.textContent.includes('color:red')).length,
    link: document.querySelectorAll('a[href^="javascript"], img[src^="javascript"]').length,
    red: getComputedStyle(document.body).color === 'rgb(255, 0, 0)',
})"""
"""What of the payloads exists in the page (all must be 0 / false)."""
CLEAN = {"img": 0, "svg": 0, "iframe": 0, "style": 0, "link": 0, "red": False}


def upload(page: Any, name: str, content: str) -> None:
    page.locator("input[type=file]").first.set_input_files(
        files=[{"name": name, "mimeType": "application/json", "buffer": content.encode()}]
    )


def watch_dialogs(page: Any) -> list[str]:
    dialogs: list[str] = []

    def on_dialog(dialog: Any) -> None:
        dialogs.append(dialog.message)
        dialog.dismiss()

    page.on("dialog", on_dialog)
    return dialogs


def test_hostile_fields_and_file_names_are_shown_as_text(page: Any) -> None:
    dialogs = watch_dialogs(page)
    assert page.evaluate(INJECTED) == CLEAN
    open_folder(page, "Export")
    head = {"format": "redundancy-lab-session", "version": 1}
    for i, payload in enumerate(PAYLOADS):
        # A field the loader refuses and quotes in its message, in a file named like the payload.
        doc = {**head, "inputs": {"radius": 1, "center": 6, "cost": payload}}
        name = f"{payload}.json"
        upload(page, name, json.dumps(doc))
        page.get_by_text(f"Could not load {name}").first.wait_for(timeout=10_000)
        for shown in page.get_by_text(f"Could not load {name}").all():  # the message area and the notification
            message = shown.locator("xpath=..").inner_text()  # the bold lead-in and the rest
            assert "inputs.cost must be one of velocity, kinetic" in message and payload in message, (i, message)
        assert page.evaluate(INJECTED) == CLEAN, payload
    doc = {**head, "inputs": {"radius": 1, "center": 6, "start": {"elbow": PAYLOADS[0]}}}
    upload(page, "elbow.json", json.dumps(doc))
    page.get_by_text(f"inputs.start.elbow must be one of up, down, got '{PAYLOADS[0]}'").first.wait_for(timeout=10_000)
    page.wait_for_timeout(500)  # let any script that could have been injected run
    assert page.evaluate(INJECTED) == CLEAN
    assert dialogs == []
    assert meta_valid(page)


def test_hostile_solution_labels_are_shown_as_text_in_the_solutions_table(page: Any) -> None:
    dialogs = watch_dialogs(page)
    labels = [p for p in PAYLOADS if len(p) <= 32]
    mus = [-0.0345067, 4.88272, 9.0e5]  # A and B, and one that cannot be re-found (its label goes into a message)
    doc = {
        "format": "redundancy-lab-session",
        "version": 1,
        "inputs": {"radius": 1, "center": 6},
        "solutions": [{"label": lbl, "mu_f": [mus[i % len(mus)] + 1e-3 * (i // len(mus))]} for i, lbl in enumerate(labels)],
        "selected": labels[0],
    }
    open_folder(page, "Export")
    upload(page, "labels.json", json.dumps(doc))
    wait_meta(page, "sweep", "m.solutions.length >= 2", timeout_ms=60_000)
    page.get_by_text(labels[0]).first.wait_for(timeout=20_000)
    page.wait_for_timeout(800)
    text = page.locator("body").inner_text()
    shown = [lbl for lbl in labels if lbl in text]
    assert len(shown) >= 3, (shown, text[:2000])  # the re-found ones in the table, the lost ones in the messages
    assert page.evaluate(INJECTED) == CLEAN
    assert dialogs == []


def meta_valid(page: Any) -> bool:
    return bool(page.evaluate("() => window.__meta('sweep').valid === true"))


def test_a_file_over_the_size_limit_is_refused_before_upload(page: Any, dashboard: Any) -> None:
    open_folder(page, "Export")
    upload(page, "big.json", " " * 1_600_000)
    page.get_by_text("the file has 1,600,000 bytes; a session file may have at most 1,000,000").first.wait_for(timeout=20_000)
    assert "refused before upload" in page.locator("body").inner_text()
    assert all(not s.client.gui._current_file_upload_states for s in dashboard.sessions.values())  # nothing buffered
    assert meta_valid(page)
