"""``curvitrack study heave``: the heave predictor's z / vz forecasts beside CurviTrack's own z."""

from __future__ import annotations

from pathlib import Path

import click


@click.command()
@click.argument(
    "runs", nargs=-1, required=True, type=click.Path(exists=True, file_okay=False, path_type=Path)
)
@click.option("--sensor", default="apriltag", show_default=True, help="Pose sensor log to feed.")
@click.option(
    "--horizons", default="0.05,0.25,0.5,1", show_default=True, help="Comma-separated [s]."
)
@click.option("--warmup", type=float, default=25.0, show_default=True, help="Not scored [s].")
@click.option(
    "--config",
    "config_path",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="TOML of HeaveConfig fields (default: the defaults).",
)
def heave(
    runs: tuple[Path, ...], sensor: str, horizons: str, warmup: float, config_path: Path | None
) -> None:
    """Score deck heave forecasts on simulated RUNS (folders of `curvitrack simulate`).

    Prints the mean absolute z [m] and vz [m/s] errors per horizon of the heave predictor
    (Gupta et al. 2022) and of CurviTrack's own z, what the autopilot uses with
    `heave_predictor = false`.
    """
    from curvitrack.cli.predictor_options import parse_horizon_option
    from curvitrack.configbase import load_config, require_finite
    from curvitrack.io.poselog import read_pose_log
    from curvitrack.io.sensor_logs import sensor_file_name
    from curvitrack.prediction.config import HeaveConfig
    from curvitrack.studies.heave_forecast import score_heave_forecasts

    taus = parse_horizon_option(horizons)
    require_finite("--warmup", warmup, non_negative=True)
    config = HeaveConfig() if config_path is None else load_config(HeaveConfig, config_path)
    pose_file = sensor_file_name(sensor)
    # every run's logs read before the table starts: a bad one is an error without a half table
    logs = [(run, read_pose_log(run / "truth.csv"), read_pose_log(run / pose_file)) for run in runs]
    click.echo(f"{'run':28s} {'forecast':14s} " + " ".join(f"z@{h:g}s vz@{h:g}s" for h in taus))
    for run, truth, poses in logs:
        scores = score_heave_forecasts(truth, poses, {"heave": config}, taus, warmup=warmup)
        for name, errors in scores.items():
            cells = " ".join(
                f"{z:7.3f} {vz:7.3f}" for z, vz in zip(errors.z, errors.vz, strict=True)
            )
            click.echo(f"{run.name:28s} {name:14s} {cells}")
