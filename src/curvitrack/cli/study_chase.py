"""``curvitrack study chase``: the paper's chasing-and-landing study (Figs. 4, 5, landings)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from curvitrack.cli import study_options as options
from curvitrack.cli.camera_options import camera_option, camera_values, check_camera
from curvitrack.cli.conditions_option import conditions_option
from curvitrack.cli.vehicle_options import check_vehicle_values, vehicle_options, vehicle_values

if TYPE_CHECKING:
    from curvitrack.studies.chase_study import ChaseStudyConfig
    from curvitrack.studies.session import StudyOptions


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for table.md, attempts.csv, results.json and the two PNGs.",
)
@click.option("--attempts", type=int, default=50, show_default=True, help="Attempts per method.")
@click.option("--seed", type=int, default=0, show_default=True, help="Base seed (attempt i: +i).")
@options.methods_option
@click.option("--vessel", default="fast", show_default=True, help="Vessel preset.")
@click.option("--speed", type=float, default=3.0, show_default=True, help="Vessel speed [m/s].")
@click.option(
    "--speeds",
    callback=options.comma_numbers,
    default=None,
    help="Comma-separated vessel speeds [m/s], e.g. 3,3.5,4,4.5,5: run the study at each (same "
    "seeds) into OUT/chase-<speed>ms/ and write OUT/speeds.md, speeds.json and speeds.png.",
)
@click.option(
    "--scenario",
    default="triangle",
    show_default=True,
    help="The deck's path: triangle, or a real-world preset of the paper: land-board (up to "
    "5 m/s), towed-dinghy (up to 2 m/s), usv-5m (up to 3 m/s); give --speed within it.",
)
@conditions_option
@click.option(
    "--sea-state",
    default="vrx-task",
    show_default=True,
    help="Wave preset; given, it replaces the rung's waves (--conditions).",
)
@click.option(
    "--lkf-sensors",
    type=click.Choice(["apriltag", "four"]),
    default="apriltag",
    show_default=True,
    help="What the 12D LKF fuses: the same AprilTag poses as CurviTrack, or AprilTag, UVDAR, "
    "GNSS and IMU (the paper's baseline setup).",
)
@click.option(
    "--start",
    type=click.Choice(["following", "ahead"]),
    default="following",
    show_default=True,
    help="Where each attempt's UAV starts: already following (above the deck with its velocity; "
    "the paper's protocol), or hovering ahead of the deck (it must acquire and catch it first).",
)
@vehicle_options
@camera_option
@options.config_file_option(
    "study settings (the fields of ChaseStudyConfig, e.g. a [chase.mission] table with "
    "view_margin = 0.0)"
)
@click.option("--json", "as_json", is_flag=True, help="Print the statistics as JSON.")
@options.study_run_options
@click.pass_context
def chase(
    ctx: click.Context,
    out: Path,
    attempts: int,
    seed: int,
    methods: list[str] | None,
    vessel: str,
    speed: float,
    speeds: list[float] | None,
    scenario: str,
    conditions_name: str,
    sea_state: str,
    lkf_sensors: str,
    start: str,
    vehicle_interface: str | None,
    vehicle_tau: float | None,
    odometry_noise: float | None,
    camera: str | None,
    config_file: Path | None,
    as_json: bool,
    run: StudyOptions,
) -> None:
    """Triangle with 120 deg turns: the UAV follows and lands with CurviTrack vs the 12D LKF.

    --conditions picks the rung of the ladder (ideal, vrx, rough: docs/simulator.md);
    --vehicle-interface the simulated UAV (docs/simulator.md, "Vehicle interfaces"); --camera
    render renders and detects every camera frame (docs/simulator.md, "The rendered camera in
    the loop"; far slower than the noise model).
    """
    from curvitrack.configbase import merge_values
    from curvitrack.errors import InputError
    from curvitrack.io.files import check_output_folder
    from curvitrack.sim.conditions import conditions
    from curvitrack.studies.chase_study import (
        ChaseStudyConfig,
        run_chase_study,
        table_markdown,
        write_outputs,
    )
    from curvitrack.studies.ladder import chase_values

    check_output_folder(out)
    if speeds is not None and options.on_command_line(ctx, "speed"):
        raise InputError("give --speed or --speeds, not both")
    rung = conditions(conditions_name)
    sources = {
        # before sea_state: a --sea-state given on the command line replaces the rung's waves
        "conditions_name": chase_values(rung),
        "scenario": {"chase": {"scenario": scenario}},
        "attempts": {"attempts": attempts},
        "seed": {"seed": seed},
        "vessel": {"chase": {"vessel": vessel}},
        "speed": {"chase": {"speed": speed}},
        "sea_state": {"chase": {"sea_state": sea_state}},
        "lkf_sensors": {"baseline_sensors": lkf_sensors},
        "start": {"chase": {"uav_start": start}},
        "methods": {} if methods is None else {"methods": methods},
    }
    defaults: dict = {}
    given: dict = {}
    for name, values in sources.items():
        if not options.on_command_line(ctx, name):
            defaults = merge_values(defaults, values)
        else:
            given = merge_values(given, values)
    vehicle = vehicle_values(vehicle_interface, vehicle_tau, odometry_noise)
    vehicle |= camera_values(camera)
    given = merge_values(given, {"chase": vehicle} if vehicle else {})
    config = options.study_config(ChaseStudyConfig, config_file, given, defaults)
    check_vehicle_values(vehicle, config.chase.vehicle_interface)
    check_camera(config.chase.camera)
    if speeds is not None:
        _sweep(config, speeds, out, run, as_json=as_json)
        return
    result = run_chase_study(config, **run)
    wall = f"{len(result.records)} methods x {config.attempts} attempts in {result.wall:.0f} s"
    report = f"{table_markdown(result)}\n{wall}"
    options.echo_study(as_json, result.as_json(), report, write_outputs(out, result))


def _sweep(
    config: ChaseStudyConfig, speeds: list[float], out: Path, run: StudyOptions, *, as_json: bool
) -> None:
    from curvitrack.studies.chase_sweep import (
        run_speed_sweep,
        sweep_json,
        sweep_table_markdown,
        write_sweep_outputs,
    )

    def announce(speed: float) -> None:
        if not as_json:
            click.echo(f"chase study at {speed:g} m/s ...", err=True)

    points = run_speed_sweep(config, speeds, out, announce=announce, **run)
    written = write_sweep_outputs(out, points)
    options.echo_study(as_json, sweep_json(points), sweep_table_markdown(points), written)
