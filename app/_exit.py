"""Exit statuses of ``redundancy-lab``: each means one thing, in text and ``--json`` mode alike.

======  =====================================================================================
status  meaning
======  =====================================================================================
0       done: the command ran and (for a search) found what it looked for
1       ran, but the search failed: ``solve``/``lift`` did not converge, ``continue`` stopped
        before the end, ``catalog`` found no periodic solution in the range. ``--json``
        still prints the result, whose ``status``/``complete`` fields say what happened.
2       bad input, refused with a one-line message and no result: an unreadable or
        out-of-range flag (the message quotes the bound), an unreachable circle, a start
        off the start point, a homotopy class with no solution, a busy port
3       internal error: a bug, reported in one line (set ``REDUNDANCY_LAB_TRACEBACK=1`` for
        the traceback)
130     interrupted (Ctrl-C), at any moment including the first imports
141     stdout was closed by its reader (``redundancy-lab sweep --json | head``), as for
        any program killed by SIGPIPE (128 + 13)
======  =====================================================================================

This module imports nothing, so the console script can use it before numpy and
numba load.
"""

from __future__ import annotations

EXIT_OK = 0
"""The command ran and found what it looked for."""
EXIT_SEARCH_FAILED = 1
"""The command ran but its search failed or found no solution (the result is still printed)."""
EXIT_BAD_INPUT = 2
"""Bad input: a one-line message on stderr, no result."""
EXIT_INTERNAL = 3
"""A bug: a one-line message on stderr (the traceback with ``REDUNDANCY_LAB_TRACEBACK=1``)."""
EXIT_INTERRUPTED = 130
"""Ctrl-C (128 + SIGINT)."""
EXIT_BROKEN_PIPE = 141
"""The reader of stdout went away (128 + SIGPIPE)."""

EPILOG = """exit status: 0 done; 1 the search failed or found no solution (--json still prints the result);
2 bad input (one line on stderr); 3 internal error (a bug); 130 interrupted; 141 stdout closed by its reader."""
"""The exit statuses in one paragraph, for ``--help``."""
