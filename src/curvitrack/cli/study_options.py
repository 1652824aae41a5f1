"""The study engine's options, shared by every study command and ``reproduce``."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click


def engine_options(command: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``--workers``, ``--scheduler`` and ``--restart`` (docs/studies.md, "Study engine")."""
    options = (
        click.option(
            "--workers",
            type=int,
            default=None,
            help="Local worker processes (a Dask LocalCluster; default: the core count); "
            "1 runs the attempts in this process.",
        ),
        click.option(
            "--scheduler",
            default=None,
            metavar="tcp://HOST:PORT",
            help="Run on this running Dask cluster (dask scheduler / dask worker, dask-jobqueue) "
            "instead of local workers.",
        ),
        click.option(
            "--restart",
            is_flag=True,
            help="Discard the attempts stored in OUT (by default a rerun resumes them, and a "
            "changed configuration is refused).",
        ),
    )
    for option in reversed(options):
        command = option(command)
    return command
