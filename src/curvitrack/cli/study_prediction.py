"""``curvitrack study prediction``: the paper's Table I and Fig. 3 in our simulator."""

from __future__ import annotations

import json
from pathlib import Path

import click

from curvitrack.cli.conditions_option import (
    conditions_option,
    resolve_conditions,
    sea_state_option,
)
from curvitrack.cli.predictor_options import lateral_drag_option, predictor_overrides
from curvitrack.cli.study_options import engine_options, on_command_line


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for table.md, table.csv, predictions.png, results.json.",
)
@click.option(
    "--duration", type=float, default=120.0, show_default=True, help="Simulated time [s]."
)
@click.option("--speed", type=float, default=1.3, show_default=True, help="Vessel speed [m/s].")
@click.option("--vessel", default="wamv", show_default=True, help="Vessel preset.")
@click.option(
    "--scenario",
    "real_world",
    default=None,
    help="A real-world preset in place of the vessel on the figure-8: land-board, towed-dinghy "
    "or usv-5m (docs/simulator.md); --speed then defaults to the preset's (5, 2, 3 m/s).",
)
@conditions_option
@sea_state_option
@click.option("--seed", type=int, default=7, show_default=True, help="Evaluation seed.")
@lateral_drag_option
@click.option("--json", "as_json", is_flag=True, help="Print the statistics as JSON.")
@engine_options
def prediction(
    out: Path,
    duration: float,
    speed: float,
    vessel: str,
    real_world: str | None,
    conditions_name: str,
    sea_state: str | None,
    seed: int,
    lateral_drag: float | None,
    as_json: bool,
    workers: int | None,
    scheduler: str | None,
    restart: bool,
) -> None:
    """WAM-V on the figure-8: CurviTrack (AprilTag only) vs 12D LKF and 3D UKF (four sensors)."""
    from curvitrack.configbase import build_config
    from curvitrack.io.files import check_output_folder
    from curvitrack.studies.engine import check_workers
    from curvitrack.studies.ladder import prediction_values
    from curvitrack.studies.prediction_cases import CaseSettings
    from curvitrack.studies.prediction_study import (
        run_prediction_study,
        table_markdown,
        write_outputs,
    )

    check_workers(workers, scheduler)
    rung = resolve_conditions(conditions_name, sea_state)
    if real_world is not None:
        from curvitrack.errors import InputError
        from curvitrack.sim.real_world import REAL_WORLD_SCENARIOS

        if real_world not in REAL_WORLD_SCENARIOS:
            raise InputError(
                f"--scenario: unknown real-world scenario {real_world!r}; valid: "
                f"{', '.join(REAL_WORLD_SCENARIOS)}"
            )
        if not on_command_line(click.get_current_context(), "speed"):
            speed = REAL_WORLD_SCENARIOS[real_world][0]
    check_output_folder(out)
    settings = build_config(
        CaseSettings,
        {
            "duration": duration,
            "speed": speed,
            "vessel": vessel,
            "real_world": real_world,
            **prediction_values(rung),
        },
        source="study options",
    )
    overrides = predictor_overrides(lateral_drag)
    result = run_prediction_study(
        settings,
        seed=seed,
        overrides=overrides,
        workers=workers,
        scheduler=scheduler,
        out=out,
        restart=restart,
    )
    written = write_outputs(out, result, settings)
    if as_json:
        click.echo(json.dumps(result.as_json(), indent=2))
        return
    click.echo(table_markdown(result))
    for name, path in written.items():
        click.echo(f"{name:>12}: {path}")
