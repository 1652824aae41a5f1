"""``curvitrack reproduce``: the prediction and chase studies and one report, in one command."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import click

from curvitrack.cli.study_options import engine_options

#: study sizes as config overrides of the prediction study (CaseSettings), the chase study
#: (ChaseStudyConfig; also on the real-world presets: ``real_world_chase``), the
#: leave-one-vessel-out study and the vehicle study (VehicleStudyConfig). What runs is fixed in
#: curvitrack.studies.reproduction; the default
#: size was chosen to finish in about half an hour on the project's 2-core machine on a slow day
#: (measured: docs/studies.md), ``--attempts 50`` gives the paper's 50 attempts per speed.
SIZES: dict[str, dict[str, dict]] = {
    "default": {
        "prediction": {"duration": 120.0},
        "chase": {"attempts": 20},
        "real_world_chase": {"attempts": 5},
        "generalization": {"cases_per_vessel": 3, "duration": 40.0, "budget": 3},
        "vehicles": {"attempts": 3, "response_times": [0.2, 0.6], "speeds": [3.0, 4.0]},
    },
    "quick": {
        "prediction": {"duration": 60.0},
        "chase": {"attempts": 2},
        "real_world_chase": {"attempts": 1},
        "generalization": {"cases_per_vessel": 1, "duration": 30.0, "budget": 1},
        "vehicles": {"attempts": 1, "response_times": [0.6], "speeds": [3.0]},
    },
}


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for report.md, prediction/ and chase/.",
)
@click.option("--quick", is_flag=True, help="A small run (a few minutes on 2 cores).")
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
    """Run the paper's studies (prediction on three rungs, leave one vessel out, chase on ideal
    and vrx, the real-world presets) and the vehicle-interface study, and write OUT/report.md.

    An earlier OUT/report.md is removed before the studies start and the new one is written last,
    so that an interrupted run never leaves a report beside files it does not describe.
    """
    from curvitrack.io.files import check_output_folder
    from curvitrack.studies.engine import Engine, check_workers

    size = SIZES["quick" if quick else "default"]
    if attempts is not None and attempts < 1:
        raise click.BadParameter("must be >= 1", param_hint="--attempts")
    check_workers(workers, scheduler)
    check_output_folder(out)
    chase_values = {**size["chase"], "seed": seed}
    if attempts is not None:
        chase_values["attempts"] = attempts
    stale = out / "report.md"
    if stale.is_file():  # it describes the files this run replaces: an interrupted run keeps none
        stale.unlink()
        click.echo(f"removed the earlier {stale}; the new one is written when every study is done")
    engine = Engine(workers, scheduler)
    click.get_current_context().call_on_close(engine.close)  # also after an error or Ctrl-C
    report = _run_all(
        out, size, chase_values, engine, restart=restart, progress=not no_progress,
        command=f"curvitrack reproduce --out {out}{' --quick' if quick else ''} "
        f"--attempts {chase_values['attempts']} --workers {engine.workers} --seed {seed}",
    )  # fmt: skip
    click.echo(f"report: {report}")


def _run_all(out: Path, size: dict, chase_values: dict, engine, **options) -> Path:
    """Every study of :mod:`curvitrack.studies.reproduction` on ``engine``, then the report."""
    from curvitrack.studies.ladder import ladder_table_markdown, write_ladder_figure
    from curvitrack.studies.prediction_study import table_markdown
    from curvitrack.studies.report import LadderSection, RealWorldSection, write_report
    from curvitrack.studies.reproduction import Reproduction

    restart, progress, command = options["restart"], options["progress"], options["command"]
    timings: dict[str, float] = {}
    plan = Reproduction(out, engine, restart, progress, click.echo)
    seed = {"seed": chase_values["seed"]}
    with _timed(timings, "prediction (3 rungs)"):
        ladder = plan.prediction_ladder(size["prediction"])
    ideal = ladder["ideal"]
    results = {rung: run.result for rung, run in ladder.items()}
    figure = write_ladder_figure(out / "prediction-ladder.png", results)
    with _timed(timings, "generalization"):
        lovo = plan.generalization(size["generalization"])
    with _timed(timings, "chase (ideal, vrx)"):
        sweeps = plan.chase_rungs(chase_values)
    with _timed(timings, "real-world scenarios"):
        predictions = plan.real_world_prediction(size["prediction"])
        chases = plan.real_world_chases({**size["real_world_chase"], **seed})
    with _timed(timings, "vehicle interfaces"):
        vehicles = plan.vehicles({**size["vehicles"], **seed})
    header = ideal.files["table.md"].read_text().split("|", 1)[0]
    points, sweep_figure = sweeps["ideal"]
    return write_report(
        out,
        prediction_table=table_markdown(ideal.result),
        prediction_header=header,
        prediction_figure=ideal.files["figure"],
        generalization=lovo,
        chases=points,
        sweep_figure=sweep_figure,
        ladder=LadderSection(ladder_table_markdown(results), figure),
        vrx_chases=sweeps.get("vrx"),
        real_world=RealWorldSection(
            [
                (f"`{r.settings.real_world}` at {r.settings.speed:g} m/s", table_markdown(r.result))
                for r in predictions
            ],
            [(f"`{c.scenario}` at {c.speed:g} m/s", c.result, c.files) for c in chases],
        ),
        vehicles=vehicles,
        command=command,
        timings=timings,
    )


@contextmanager
def _timed(timings: dict[str, float], name: str) -> Iterator[None]:
    start = time.perf_counter()
    yield
    timings[name] = time.perf_counter() - start
