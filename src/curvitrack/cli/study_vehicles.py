"""``curvitrack study vehicles``: the autopilot on each simulated vehicle interface against its
response time and the deck's speed (:mod:`curvitrack.studies.vehicle_study`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from curvitrack.cli import study_options as options

if TYPE_CHECKING:
    from curvitrack.studies.session import StudyOptions


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for vehicles.md, vehicles.json, landing_rate.png and the study store.",
)
@options.list_option(
    "--interfaces", False, "vehicle interfaces [default: mrs,velocity-lag,px4-velocity]"
)
@options.list_option(
    "--taus", True, "nominal response times [s] [default: 0.05,0.1,0.2,0.3,0.45,0.6]"
)
@options.list_option("--speeds", True, "deck speeds [m/s] [default: 2,3,4,5]")
@click.option("--attempts", type=int, default=None, help="Attempts per cell and speed [10].")
@options.grid_study_options("VehicleStudyConfig", "the cells")
def vehicles(
    out: Path,
    interfaces: list[str] | None,
    taus: list[float] | None,
    speeds: list[float] | None,
    attempts: int | None,
    seed: int | None,
    rung: str | None,
    config_file: Path | None,
    as_json: bool,
    run: StudyOptions,
) -> None:
    """Each vehicle interface, set to each response time and identified by a step test, chases
    and lands on the triangle at each speed (CurviTrack, the vrx rung).

    --json prints {INTERFACE: {TAU: {SPEED: {median_follow_m, p95_follow_m, landings, attempts,
    crashed, max_limit_excess}}}}.
    """
    from curvitrack.io.files import check_output_folder
    from curvitrack.studies.vehicle_study import (
        VehicleStudyConfig,
        report_markdown,
        run_vehicle_study,
        write_outputs,
    )

    check_output_folder(out)
    given = options.given_options(
        {"interfaces": interfaces, "response_times": taus, "speeds": speeds,
         "attempts": attempts, "seed": seed, "rung": rung}
    )  # fmt: skip
    config = options.study_config(VehicleStudyConfig, config_file, given)
    result = run_vehicle_study(config, **run)
    options.echo_study(
        as_json, result.as_json(), report_markdown(result), write_outputs(out, result)
    )
