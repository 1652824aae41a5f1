"""Options shared by the study commands: the study engine's (also ``reproduce``) and the study
settings file."""

from __future__ import annotations

import functools
import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from curvitrack.configbase import ConfigT

if TYPE_CHECKING:
    from curvitrack.studies.session import StudyOptions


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


def grid_study_options(config_name: str, json_what: str) -> Callable[..., Any]:
    """The options of a study over a grid of cells run on the ladder (``study vehicles``,
    ``study camera``): ``--seed``, ``--conditions`` (the parameter ``rung``), ``--config`` (a
    TOML of ``config_name``'s fields) and ``--json`` (print ``json_what``), then
    :func:`study_run_options`."""
    options = (
        click.option("--seed", type=int, default=None, help="Base seed (attempt i: +i) [0]."),
        click.option("--conditions", "rung", default=None, help="The ladder's rung [vrx]."),
        config_file_option(f"{config_name} fields (a [study.chase] table for the closed loop)"),
        click.option("--json", "as_json", is_flag=True, help=f"Print {json_what} as JSON."),
    )

    def decorate(command: Callable[..., Any]) -> Callable[..., Any]:
        command = study_run_options(command)
        for option in reversed(options):
            command = option(command)
        return command

    return decorate


def study_run_options(command: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``--no-progress`` and the engine's options (:func:`engine_options`) to a study
    command, which receives them, checked, as one argument ``run``: the
    :class:`~curvitrack.studies.session.StudyOptions` of its study (``out``: its ``--out``)."""

    @functools.wraps(command)
    def with_run_options(
        *args: Any,
        workers: int | None,
        scheduler: str | None,
        restart: bool,
        no_progress: bool,
        **kwargs: Any,
    ) -> Any:
        from curvitrack.studies.engine import check_workers

        check_workers(workers, scheduler)
        run: StudyOptions = {
            "workers": workers, "scheduler": scheduler, "restart": restart,
            "progress": not no_progress, "out": kwargs.get("out"),
        }  # fmt: skip
        return command(*args, run=run, **kwargs)

    progress = click.option("--no-progress", is_flag=True, help="No progress bar.")
    return engine_options(progress(with_run_options))


def on_command_line(ctx: click.Context, name: str) -> bool:
    """Whether the option (parameter ``name``) was given, not left at its default."""
    return ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT


def given_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """The options given on the command line: those that are not None (the config's default)."""
    return {name: value for name, value in options.items() if value is not None}


def list_option(name: str, numbers: bool, what: str) -> Callable[..., Any]:
    """``name A,B,...``: a comma-separated list of ``what`` (numbers or names, parsed by
    :func:`comma_numbers` / :func:`comma_names`), None when not given (the config's default)."""
    parse = comma_numbers if numbers else comma_names
    return click.option(name, callback=parse, default=None, help=f"Comma-separated {what}.")


def comma_numbers(
    ctx: click.Context, param: click.Parameter, value: str | None
) -> list[float] | None:
    """Click callback: ``"2,3.5"`` -> ``[2.0, 3.5]`` (None stays None: the config's default)."""
    if value is None:
        return None
    try:
        return [float(part) for part in value.split(",")]
    except ValueError:
        raise click.BadParameter(f"need numbers separated by commas, got {value!r}") from None


def comma_names(ctx: click.Context, param: click.Parameter, value: str | None) -> list[str] | None:
    """Click callback: ``"a, b"`` -> ``["a", "b"]`` (None stays None: the config's default)."""
    return None if value is None else [part.strip() for part in value.split(",")]


def study_config(
    model: type[ConfigT],
    config_file: Path | None,
    given: dict[str, Any],
    defaults: dict[str, Any] | None = None,
    what: str = "study options",
) -> ConfigT:
    """A study's config: ``defaults`` (e.g. a rung's values), then the ``--config`` TOML file,
    then the options ``given`` on the command line; errors name the file and the field."""
    from curvitrack.configbase import build_config, merge_values, read_toml

    from_file = read_toml(config_file) if config_file is not None else {}
    source = f"{config_file} and {what}" if config_file else what
    values = merge_values(merge_values(defaults or {}, from_file), given)
    return build_config(model, values, source=source)


def echo_study(as_json: bool, payload: Any, report: str, written: Mapping[str, Path]) -> None:
    """A study's result on stdout: its JSON ``payload`` with ``--json``, else its Markdown
    ``report`` and the files it wrote."""
    if as_json:
        click.echo(json.dumps(payload, indent=2))
        return
    click.echo(report)
    echo_written(written)


def echo_written(written: Mapping[str, Path]) -> None:
    """One line per file a study wrote: its role and its path."""
    width = max((len(name) for name in written), default=0)
    for name, path in written.items():
        click.echo(f"{name:>{width}}: {path}")
