"""Commands of the ``vpr`` package for the ``panonav`` command line (see :mod:`agents.cli`)."""

from __future__ import annotations

import argparse


def register(commands: argparse._SubParsersAction, bench: argparse._SubParsersAction) -> None:
    """Add this package's commands to ``commands`` and its benchmarks to ``bench``."""
