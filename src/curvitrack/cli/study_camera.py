"""``curvitrack study camera``: the AprilTag noise model against the rendered camera and the real
detector, and the model refitted to them (:mod:`curvitrack.studies.camera_study`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from curvitrack.cli import study_options as options

if TYPE_CHECKING:
    from curvitrack.studies.session import StudyOptions


@click.command()
@click.option(
    "--out", required=True, type=click.Path(file_okay=False, path_type=Path),
    help="Folder for camera.md, camera.json, refit.toml, the figures and the study store.",
)  # fmt: skip
@options.list_option("--speeds", True, "deck speeds [m/s] [default: 3,4]")
@click.option(
    "--attempts", type=int, default=None,
    help="Chase attempts per method, speed and camera mode [10].",
)  # fmt: skip
@options.list_option(
    "--methods", False, "predictors of the chase attempts [default: curvitrack,lkf12]"
)
@click.option("--flights", type=int, default=None, help="Range flights per height and speed [2].")
@options.grid_study_options("CameraStudyConfig", "the study's statistics")
def camera(
    out: Path,
    speeds: list[float] | None,
    attempts: int | None,
    methods: list[str] | None,
    flights: int | None,
    seed: int | None,
    rung: str | None,
    config_file: Path | None,
    as_json: bool,
    run: StudyOptions,
) -> None:
    """Fly the same chases with the noise model (--camera model) and with rendered images and
    the AprilTag detector (--camera render); compare detection rate, errors against range,
    outliers and dropout bursts; refit the model to the rendered chain and check it.

    Needs curvitrack[camera] (OpenCV, pupil-apriltags).
    """
    from curvitrack.cli.camera_options import check_camera
    from curvitrack.io.files import check_output_folder
    from curvitrack.studies.camera_report import as_json as study_json
    from curvitrack.studies.camera_report import report_markdown, write_outputs
    from curvitrack.studies.camera_study import CameraStudyConfig, run_camera_study

    check_camera("render")
    check_output_folder(out)
    given = options.given_options(
        {"speeds": speeds, "attempts": attempts, "methods": methods, "flights": flights,
         "seed": seed, "rung": rung}
    )  # fmt: skip
    config = options.study_config(CameraStudyConfig, config_file, given)
    runs = run_camera_study(config, **run)
    options.echo_study(as_json, study_json(runs), report_markdown(runs), write_outputs(out, runs))
