"""``curvitrack study chase``: the paper's chasing-and-landing study (Figs. 4, 5, landings)."""

from __future__ import annotations

import json
from pathlib import Path

import click


@click.command()
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder for table.md, attempts.csv, results.json and the two PNGs.",
)
@click.option("--attempts", type=int, default=50, show_default=True, help="Attempts per method.")
@click.option("--seed", type=int, default=0, show_default=True, help="Base seed (attempt i: +i).")
@click.option("--workers", type=int, default=2, show_default=True, help="Parallel processes.")
@click.option("--vessel", default="fast", show_default=True, help="Vessel preset.")
@click.option("--speed", type=float, default=3.0, show_default=True, help="Vessel speed [m/s].")
@click.option("--sea-state", default="vrx-task", show_default=True, help="Wave preset.")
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
    type=click.Choice(["ahead", "following"]),
    default="ahead",
    show_default=True,
    help="Where each attempt's UAV starts: hovering ahead of the deck (it must acquire and catch "
    "it), or already following (above the deck with its velocity; the paper's protocol).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the statistics as JSON.")
@click.option("--no-progress", is_flag=True, help="No progress bar.")
def chase(
    out: Path,
    attempts: int,
    seed: int,
    workers: int,
    vessel: str,
    speed: float,
    sea_state: str,
    lkf_sensors: str,
    start: str,
    as_json: bool,
    no_progress: bool,
) -> None:
    """Triangle with 120 deg turns: the UAV follows and lands with CurviTrack vs the 12D LKF."""
    from curvitrack.configbase import build_config
    from curvitrack.errors import InputError
    from curvitrack.studies.chase_study import (
        ChaseStudyConfig,
        run_chase_study,
        table_markdown,
        write_outputs,
    )

    if workers < 1:
        raise InputError(f"--workers must be >= 1, got {workers}")
    config = build_config(
        ChaseStudyConfig,
        {
            "attempts": attempts,
            "seed": seed,
            "vessel": vessel,
            "speed": speed,
            "sea_state": sea_state,
            "baseline_sensors": lkf_sensors,
            "chase": {"uav_start": start},
        },
        source="study options",
    )
    result = run_chase_study(config, workers=workers, progress=not no_progress)
    written = write_outputs(out, result)
    if as_json:
        click.echo(json.dumps(result.as_json(), indent=2))
        return
    click.echo(table_markdown(result))
    click.echo(f"{len(result.records)} methods x {attempts} attempts in {result.wall:.0f} s")
    for name, path in written.items():
        click.echo(f"{name:>10}: {path}")
