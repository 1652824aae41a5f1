"""Options shared by the study commands: the study engine's (also ``reproduce``) and the study
settings file."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click


def config_file_option(what: str) -> Callable[..., Any]:
    """``--config FILE``: a TOML file of ``what`` (the settings' fields, named in the help)."""
    return click.option(
        "--config",
        "config_file",
        type=click.Path(dir_okay=False, path_type=Path),
        default=None,
        help=f"TOML file of {what}; options given on the command line override it.",
    )


def methods_option(command: Callable[..., Any]) -> Callable[..., Any]:
    """``--methods A,B``: the predictors a study compares (built-ins and installed plugins),
    checked by name; ``None`` when not given (the settings file's or the study's default)."""

    def parse(ctx: click.Context, param: click.Parameter, value: str | None) -> list[str] | None:
        from curvitrack.cli.predictor_options import parse_methods_option

        return None if value is None else parse_methods_option(value)

    return click.option(
        "--methods",
        default=None,
        callback=parse,
        help="Comma-separated predictors to compare (built-ins or installed plugins) [default: "
        "curvitrack,lkf12]. A method's attempts do not depend on the others', so another method "
        "on the same --out runs only its own attempts.",
    )(command)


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
