"""CLI commands of the homotopy features (optimize-start, local)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:  # noqa: SLF001
    """Add this module's subcommands (being written)."""
    del sub
