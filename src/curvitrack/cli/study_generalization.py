"""``curvitrack study generalization``: each vessel of the family left out of the tuning in turn."""

from __future__ import annotations

import json
from pathlib import Path

import click

from curvitrack.cli.study_options import engine_options


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for report.md, results.json, tuned.json, errors.png.",
)
@click.option(
    "--vessels",
    default=None,
    help="Comma-separated vessels of the family (default: all of them).",
)
@click.option(
    "--cases", type=int, default=5, show_default=True, help="Manoeuvre x speed cases per vessel."
)
@click.option(
    "--duration", type=float, default=60.0, show_default=True, help="Simulated time per case [s]."
)
@click.option(
    "--budget",
    type=int,
    default=8,
    show_default=True,
    help="Tuning evaluations per method and left-out vessel (the same for every method).",
)
@click.option("--sea-state", default="vrx-task", show_default=True, help="Wave preset.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the family's cases.")
@click.option("--quiet", is_flag=True, help="No progress lines.")
@click.option("--json", "as_json", is_flag=True, help="Print the statistics as JSON.")
@engine_options
def generalization(
    out: Path,
    vessels: str | None,
    cases: int,
    duration: float,
    budget: int,
    sea_state: str,
    seed: int,
    quiet: bool,
    as_json: bool,
    workers: int | None,
    scheduler: str | None,
    restart: bool,
) -> None:
    """Leave one vessel out: tune every method on the others, score it on the one left out.

    Methods: the self-calibrating CurviTrack (curvitrack), the paper's fixed-Ky/m CurviTrack
    (curvitrack_fixed), the 12D LKF (lkf12) and the 3D UKF (ukf3d, with a vessel model made from
    the tuning vessels), all on the deck pose alone.
    """
    from curvitrack.configbase import build_config
    from curvitrack.io.files import check_output_folder
    from curvitrack.studies.generalization import (
        GeneralizationSettings,
        goals_markdown,
        run_generalization_study,
        write_outputs,
    )

    values = {
        "cases_per_vessel": cases,
        "duration": duration,
        "budget": budget,
        "sea_state": sea_state,
        "seed": seed,
    }
    if vessels is not None:
        values["vessels"] = tuple(v.strip() for v in vessels.split(",") if v.strip())
    settings = build_config(GeneralizationSettings, values, source="study options")
    check_output_folder(out)
    say = None if quiet or as_json else (lambda line: click.echo(line, err=True))
    result = run_generalization_study(
        settings, workers=workers, scheduler=scheduler, out=out, restart=restart, progress=say
    )
    written = write_outputs(out, result)
    if as_json:
        click.echo(json.dumps(result.as_json(), indent=2))
        return
    click.echo(goals_markdown(result))
    for name, path in written.items():
        click.echo(f"{name:>12}: {path}")
