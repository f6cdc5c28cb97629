"""CLI commands of the homotopy classes: catalog, lift, continue."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:  # noqa: SLF001
    """Add this module's subcommands (none yet)."""
    del sub
