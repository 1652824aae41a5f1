"""``curvitrack reproduce``: the prediction and chase studies and one report, in one command."""

from __future__ import annotations

import time
from pathlib import Path

import click

from curvitrack.cli.study_options import engine_options

#: study sizes as config overrides of the prediction study (CaseSettings) and the chase study
#: (ChaseStudyConfig). The default fits the 15-minute budget on the project's 2-core machine,
#: --quick the 3-minute one (measured: docs/studies.md).
SIZES: dict[str, dict[str, dict]] = {
    "default": {
        "prediction": {"duration": 120.0},
        "chase": {"attempts": 50},
        "generalization": {"cases_per_vessel": 3, "duration": 40.0, "budget": 3},
    },
    "quick": {
        "prediction": {"duration": 60.0},
        "chase": {"attempts": 8},
        "generalization": {"cases_per_vessel": 1, "duration": 30.0, "budget": 1},
    },
}
#: vessel speeds of the chase study [m/s], fixed before they were measured: from 3 m/s, the
#: paper's fastest water run (the study's default), in 0.5 m/s steps to 5 m/s, the paper's fastest
#: chase; on the triangle the turn yaw rate is speed / 10 m, 0.3 to 0.5 rad/s.
SPEEDS = (3.0, 3.5, 4.0, 4.5, 5.0)


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for report.md, prediction/ and chase/.",
)
@click.option("--quick", is_flag=True, help="A small run (under a minute on 2 cores).")
@click.option(
    "--attempts", type=int, default=None, help="Chase attempts per method (overrides the size)."
)
@click.option("--seed", type=int, default=0, show_default=True, help="Chase study base seed.")
@click.option("--no-progress", is_flag=True, help="No progress bar.")
@engine_options
def reproduce(
    out: Path,
    quick: bool,
    attempts: int | None,
    seed: int,
    no_progress: bool,
    workers: int | None,
    scheduler: str | None,
    restart: bool,
) -> None:
    """Run the paper's prediction and chase studies and write OUT/report.md.

    An earlier OUT/report.md is removed before the studies start and the new one is written last,
    so that an interrupted run never leaves a report beside files it does not describe.
    """
    from curvitrack.configbase import build_config
    from curvitrack.io.files import check_output_folder
    from curvitrack.studies import prediction_study
    from curvitrack.studies.chase_study import ChaseStudyConfig
    from curvitrack.studies.chase_sweep import run_speed_sweep, write_sweep_outputs
    from curvitrack.studies.engine import Engine, check_workers
    from curvitrack.studies.generalization import (
        GeneralizationSettings,
        run_generalization_study,
    )
    from curvitrack.studies.generalization import write_outputs as write_generalization
    from curvitrack.studies.prediction_cases import CaseSettings
    from curvitrack.studies.report import write_report

    size = SIZES["quick" if quick else "default"]
    check_workers(workers, scheduler)
    engine = Engine(workers, scheduler)
    click.get_current_context().call_on_close(engine.close)  # also after an error or Ctrl-C
    workers = engine.workers
    check_output_folder(out)
    chase_values = {**size["chase"], "seed": seed}
    if attempts is not None:
        chase_values["attempts"] = attempts
    chase_config = build_config(ChaseStudyConfig, chase_values, source="reproduce options")
    attempts = chase_config.attempts
    settings = build_config(CaseSettings, size["prediction"], source="reproduce options")
    duration = settings.duration
    stale = out / "report.md"
    if stale.is_file():  # it describes the files this run replaces: an interrupted run keeps none
        stale.unlink()
        click.echo(f"removed the earlier {stale}; the new one is written when every study is done")

    timings: dict[str, float] = {}
    start = time.perf_counter()
    click.echo(f"prediction study: {settings.vessel} on the figure-8, {duration:g} s ...")
    prediction = prediction_study.run_prediction_study(
        settings, engine=engine, out=out / "prediction", restart=restart
    )
    prediction_files = prediction_study.write_outputs(out / "prediction", prediction, settings)
    timings["prediction"] = time.perf_counter() - start

    start = time.perf_counter()
    lovo_settings = build_config(
        GeneralizationSettings, size["generalization"], source="reproduce options"
    )
    click.echo(
        f"generalization study: each vessel left out, {lovo_settings.cases_per_vessel} cases of "
        f"{lovo_settings.duration:g} s per vessel, budget {lovo_settings.budget} ..."
    )
    lovo = run_generalization_study(
        lovo_settings, engine=engine, out=out / "generalization", restart=restart
    )
    lovo_files = write_generalization(out / "generalization", lovo)
    timings["generalization"] = time.perf_counter() - start

    def announce(speed: float) -> None:
        click.echo(
            f"chase study at {speed:g} m/s: {attempts} attempts x "
            f"{len(chase_config.methods)} methods ..."
        )

    points = run_speed_sweep(
        chase_config,
        SPEEDS,
        out,
        engine=engine,
        restart=restart,
        progress=not no_progress,
        announce=announce,
    )
    timings.update({f"chase {p.speed:g} m/s": p.result.wall for p in points})
    sweep_figure = write_sweep_outputs(out, points)["figure"] if len(points) > 1 else None

    header = (prediction_files["table.md"]).read_text().split("|", 1)[0]
    report = write_report(
        out,
        prediction_table=prediction_study.table_markdown(prediction),
        prediction_header=header,
        prediction_figure=prediction_files["figure"],
        generalization=(lovo, lovo_files),
        chases=points,
        sweep_figure=sweep_figure,
        command=f"curvitrack reproduce --out {out}{' --quick' if quick else ''} "
        f"--attempts {attempts} --workers {workers} --seed {seed}",
        timings=timings,
    )
    click.echo(f"report: {report}")
