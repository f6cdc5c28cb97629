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
