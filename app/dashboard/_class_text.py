"""How the Solutions table writes a homotopy class, and why there is none where there is none.

A class the core cannot define (the path crosses a critical radius, more than 3 links,
a loop that does not close, …) is ``None`` with a reason (``Found.solution.homotopy_class.reason``). The
table writes it as the CLI does, "—", with the reason shortened beside it (its first
clause, at most :data:`SHORT_REASON` characters) and whole on hover; the distinct
reasons are written out in full below the table.
"""

from __future__ import annotations

from collections.abc import Iterable

from .. import figures
from ._text import escape_markdown as md

SHORT_REASON = 48
"""Most characters of the reason shown in the class cell (the whole reason is on hover and below the table)."""
MAX_FOOTNOTES = 3
"""Most distinct reasons written out below the table (the rest are counted)."""
NO_CLASS = "—"
"""The class cell of a solution without a class (as the CLI's "— (reason)")."""
_ATTRIBUTE = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;", "|": "&#124;"}
"""Characters replaced in an HTML attribute inside a table row (``|`` would split the row's cells)."""


def short_reason(reason: str) -> str:
    """The first clause of a reason (before its first ': '), without a leading 'the path ', cut to :data:`SHORT_REASON`.

    'the path crosses the critical radius 3.5 at t = 0.1300: the fibers …' → 'crosses the critical radius 3.5 at t = 0.1300'.
    """
    text = " ".join(str(reason).split()).split(": ", 1)[0]
    text = text.removeprefix("the path ")
    return text if len(text) <= SHORT_REASON else text[: SHORT_REASON - 1].rstrip() + "…"


def _attribute(text: str) -> str:
    flat = " ".join(str(text).split())
    return "".join(_ATTRIBUTE.get(c, c) for c in flat)


def class_cell(klass: int | None, reason: str | None) -> str:
    """Markdown of a table's class cell: '0', '+1', … or '— (short reason)' with the whole reason on hover."""
    if klass is not None:
        return figures.class_label(klass).removeprefix("class ")
    if not reason:
        return NO_CLASS
    return f"{NO_CLASS} (<abbr title='{_attribute(reason)}'>{md(short_reason(reason))}</abbr>)"


def reason_footnotes(reasons: Iterable[str | None]) -> str:
    """Markdown lines below the table: each distinct reason for a missing class, in full ('' when every class is known)."""
    distinct = list(dict.fromkeys(r for r in reasons if r))
    if not distinct:
        return ""
    lines = [f"{NO_CLASS} no homotopy class: {md(r)}" for r in distinct[:MAX_FOOTNOTES]]
    if len(distinct) > MAX_FOOTNOTES:
        lines.append(f"(and {len(distinct) - MAX_FOOTNOTES} other reasons; hover a {NO_CLASS} for its own)")
    return "  \n".join(lines)
