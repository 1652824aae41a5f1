"""``curvitrack study safety``: many chase attempts of one configuration, rare-failure rates."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from curvitrack.cli import study_options as options
from curvitrack.cli.conditions_option import conditions_option_with

if TYPE_CHECKING:
    from curvitrack.studies.session import StudyOptions


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for the study store, safety.md, safety.json, safety_histograms.png and "
    "attempts.csv; rerun on it to resume (or extend with a larger --attempts).",
)
@click.option("--attempts", type=int, default=None, help="Attempts per method [default: 3000].")
@click.option("--seed", type=int, default=None, help="Base seed (attempt i: +i) [default: 0].")
@options.methods_option
@options.config_file_option(
    "campaign settings (the fields of SafetyConfig: the chase study's, e.g. methods, and a "
    "[chase] table with speed, sea_state)"
)
@conditions_option_with("vrx")
@click.option(
    "--report",
    is_flag=True,
    help="Run nothing: report the attempts stored in OUT so far (each method's every attempt "
    "below the first one not stored, at most --attempts), reading the store only, so beside "
    "a running campaign too; writes the report's files into OUT.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the rates and percentiles as JSON.")
@options.study_run_options
@click.pass_context
def safety(
    ctx: click.Context,
    out: Path,
    attempts: int | None,
    seed: int | None,
    methods: list[str] | None,
    config_file: Path | None,
    conditions_name: str,
    report: bool,
    as_json: bool,
    run: StudyOptions,
) -> None:
    """Crash, miss and abort rates with exact upper bounds, and touchdown distributions, of
    CurviTrack and the 12D LKF at 4 m/s (one configuration, thousands of attempts).

    --conditions picks the rung of the ladder (default vrx: wind, current, wave forces and the
    UAV's localisation error; docs/simulator.md); a --config file's fields override the rung's."""
    from curvitrack.io.files import check_output_folder
    from curvitrack.sim.conditions import conditions
    from curvitrack.studies.ladder import chase_values
    from curvitrack.studies.safety import SafetyConfig, run_safety

    if report:
        _report(ctx, out, methods, attempts, as_json)
        return
    check_output_folder(out)
    rung = chase_values(conditions(conditions_name))
    given = options.given_options({"attempts": attempts, "seed": seed, "methods": methods})
    config = options.study_config(SafetyConfig, config_file, given, rung, what="campaign options")
    result = run_safety(config, **run)
    _show(out, result, as_json)


def _show(out: Path, result, as_json: bool) -> None:
    """Write the report's files into ``out``; print the report (or its JSON)."""
    from curvitrack.studies.safety import safety_markdown, write_safety_outputs

    written = write_safety_outputs(out, result)
    if as_json:
        click.echo(json.dumps(result.as_json(), indent=2))
        return
    click.echo(safety_markdown(result, out))
    for name, path in written.items():
        click.echo(f"{name:>10}: {path}")


#: the options that set up a campaign to run; --report takes the stored one instead
_RUN_OPTIONS = ("seed", "config_file", "conditions_name", "workers", "scheduler", "restart")


def _report(
    ctx: click.Context, out: Path, methods: list[str] | None, attempts: int | None, as_json: bool
) -> None:
    """``--report``: the stored prefix of the campaign in ``out`` (studies/safety_interim.py)."""
    from curvitrack.errors import InputError
    from curvitrack.studies.safety_interim import stored_safety

    flags = {param.name: param.opts[0] for param in ctx.command.params}
    given = [flags[name] for name in _RUN_OPTIONS if options.on_command_line(ctx, name)]
    if given:
        raise InputError(
            f"--report reads the stored campaign's configuration; drop {', '.join(given)}"
        )
    if attempts is not None and attempts < 1:
        raise InputError(f"--attempts must be >= 1, got {attempts}")
    result, stored = stored_safety(out, methods=methods, attempts=attempts)
    counts = ", ".join(f"{m} {s.attempts} of {stored[m]} stored" for m, s in result.methods.items())
    click.echo(f"reporting the stored attempts below the first missing one: {counts}", err=True)
    _show(out, result, as_json)
