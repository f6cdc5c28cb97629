"""Text from data, made safe for viser's markdown (which renders raw HTML).

Every piece of markdown the dashboard builds from data (file names, exception
messages, labels, loaded fields, notes, solver messages) goes through
:func:`escape_markdown`: HTML's special characters become entities, so no tag can
form (``<img onerror=…>``, ``<style>``, ``<iframe srcdoc=…>``), and every other ASCII
punctuation character is backslash-escaped, so no markdown syntax can form either
(links and images such as ``[x](javascript:…)``, autolinks, emphasis, tables, math). Line
breaks and runs of blanks become one space, so no block structure can form.
"""

from __future__ import annotations

import string

_HTML = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;"}
"""HTML's special characters and their entities."""
_PLAIN = ",;%?/"
"""ASCII punctuation with no meaning in viser's markdown (left as is, for readable sources)."""
_ESCAPES = {c: "\\" + c for c in string.punctuation if c not in _PLAIN} | _HTML
"""What each other ASCII punctuation character becomes (CommonMark lets any of them be backslash-escaped)."""
_TABLE = str.maketrans(_ESCAPES)


def escape_markdown(text: object) -> str:
    """``text`` (any object, via ``str``) as markdown that renders it literally.

    Args:
        text: The text (a file name, a message, a label, …).

    Returns:
        The same characters, escaped: HTML specials as entities, other ASCII
        punctuation with a backslash, whitespace runs (incl. line breaks) as one space.
    """
    flat = " ".join(str(text).split())
    return flat.translate(_TABLE)


DETAIL = " — technical detail: "
"""Separates a message's plain words from its technical detail (the panel folds the detail away)."""


def with_detail(plain: str, detail: object) -> str:
    """A plain-text message with its technical detail attached (see :data:`DETAIL`)."""
    return f"{plain}{DETAIL}{detail}"


PLAIN_WORDS: tuple[tuple[tuple[str, ...], str], ...] = (
    (
        ("leaves the workspace", "edge of the workspace"),
        "The arm cannot reach the whole circle. Try a smaller radius R or a centre C nearer the base.",
    ),
    (("inner", "hole of the workspace", "comes down to"), "Part of the circle is too near the base. Try a centre C further out."),
    (("of the arm's reach",), "The circle is too small to tell the solutions apart. Try a larger radius R."),
    (
        ("singular",),
        "The start pose is (nearly) straight or folded, where the arm loses a direction of motion. "
        "Try another θ₁ or fiber position s.",
    ),
    (("Every shot of the sweep failed",), "Every trial motion of the sweep failed. Try a smaller R or another start."),
    (
        ("must be", "needs", "cannot read", "at most", "at least", "is outside ["),
        "A value is out of its allowed range; the detail says which.",
    ),
)
"""(phrases of the solver's message, the same in plain words with what to try)."""
DEFAULT_WORDS = "These inputs cannot be solved. Try undoing the last change."
"""Plain words for a message no phrase of :data:`PLAIN_WORDS` matches."""


def plain_words(message: str) -> str:
    """What a solver's message means, in words a student knows, with what to try (plain text)."""
    for phrases, words in PLAIN_WORDS:
        if any(p in message for p in phrases):
            return words
    return DEFAULT_WORDS


def folded(plain: str, detail: object) -> str:
    """Markdown: ``plain`` (ready-made markdown) and the technical ``detail`` folded away below it.

    The detail sits in an HTML ``<details>`` block (HTML-escaped, so no tag can form;
    markdown is not parsed inside an HTML block, so it is not backslash-escaped).
    """
    text = " ".join(str(detail).split())
    for char, entity in _HTML.items():
        text = text.replace(char, entity)
    return f"{plain}\n\n<details><summary>technical detail</summary>{text}</details>"


HINTS = {
    "s": "fiber coordinate: where θ(t₀) sits on the self-motion loop of the start point (the arm moves, the tip stays)",
    "M_m": "measure of manipulability, the product of the singular values of J at θ(t₀); μ is searched in [−M_m, M_m]",
    "Z": "unit null-space direction of J at θ(t₀): joint velocities along Z move the arm without moving the tip",
    "‖Δθ̇‖": "‖θ̇(t₁) − θ̇(t₀)‖: how much the joint velocity jumps when the motion repeats (0: smooth from cycle to cycle)",
    "‖θ̇(t₁) − θ̇(t₀)‖": "how much the joint velocity jumps when the motion repeats (0: smooth from cycle to cycle)",
    "dδ/dμ": "how fast the end point slides along the start fiber as μ changes (0 at a fold, where two solutions meet)",
}
"""Hover explanations of the dashboard's jargon."""


def hint(term: str) -> str:
    """Markdown (inline HTML) showing ``term`` with its :data:`HINTS` explanation on hover."""
    title = HINTS[term]
    for char, entity in _HTML.items():
        title = title.replace(char, entity)
    return f"<abbr title='{title}'>{term}</abbr>"
