"""``curvitrack predict``: run one predictor over a pose log and write its predictions."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click
import numpy as np

from curvitrack.cli.predictor_options import (
    check_output_size,
    horizons_option,
    lateral_drag_option,
    parse_horizon_option,
    predictor_overrides,
)
from curvitrack.errors import InputError

if TYPE_CHECKING:
    from curvitrack.io.poselog import PoseLog
    from curvitrack.io.sensor_logs import SensorLog


def measurement_stream(log_path: Path, method: str, sensors_dir: Path | None):
    """The pose log as AprilTag poses plus, with a sensor folder, the method's other sensors."""
    from curvitrack.io.poselog import read_pose_log
    from curvitrack.io.sensor_logs import read_sensor_folder
    from curvitrack.prediction.registry import method_config
    from curvitrack.prediction.streams import merge_by_arrival

    poses = read_pose_log(log_path)
    logs: dict[str, PoseLog | SensorLog] = {"apriltag": poses}
    wanted = list(method_config(method).sensors)
    if sensors_dir is None:
        sensors = ["apriltag"]
    else:
        folder = read_sensor_folder(sensors_dir)
        folder.pop("apriltag", None)  # the pose log is the AprilTag stream
        sensors = ["apriltag", *(name for name in wanted if name in folder and name != "apriltag")]
        logs.update(folder)
    sensors = [name for name in sensors if name in wanted or name == "apriltag"]
    return poses, merge_by_arrival(logs, sensors), tuple(sensors)


@click.command()
@click.argument("log", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option(
    "--method",
    default="curvitrack",
    show_default=True,
    help="Predictor: curvitrack, lkf12 or ukf3d.",
)
@horizons_option
@click.option(
    "--out",
    required=True,
    type=click.Path(dir_okay=False, path_type=Path),
    help="CSV with t,horizon,x,y,z,heading,sx,sy (CurviTrack adds lateral_drag_per_s and "
    "noise_scale: the Ky/m [1/s] and process-noise factor it used); written atomically.",
)
@click.option(
    "--sensors",
    "sensors_dir",
    type=click.Path(file_okay=False, path_type=Path),
    help="Sensor folder written by `curvitrack simulate` (uvdar, gnss, imu for the "
    "baselines); without it every method uses the pose log alone.",
)
@lateral_drag_option
@click.option("--quiet", is_flag=True, help="No progress bar (it is shown on a terminal only).")
def predict(
    log: Path,
    method: str,
    horizons: str,
    out: Path,
    sensors_dir: Path | None,
    lateral_drag: float | None,
    quiet: bool,
) -> None:
    """Predict the deck pose HORIZONS seconds after every row of the pose LOG.

    For each row the predictor has been updated with that row and everything that arrived
    before it, nothing later. Output: one row per input row and horizon, with the predicted pose
    at t + horizon and its standard deviations in x and y [m]. At most
    rows x horizons = 10 million predictions.
    """
    from curvitrack.cli.progress import progress
    from curvitrack.io.files import check_output_file
    from curvitrack.io.table import write_table
    from curvitrack.prediction.registry import check_method, make_predictor, method_config
    from curvitrack.studies.prediction_metrics import run_predictions

    check_method(method)
    h = parse_horizon_option(horizons)
    check_output_file(out)
    poses, stream, sensors = measurement_stream(log, method, sensors_dir)
    check_output_size(len(poses), len(h), str(log))
    overrides = predictor_overrides(lateral_drag).get(method, {})
    predictor = make_predictor(method, method_config(method, sensors, **overrides))
    measurements = progress(
        stream, total=len(stream), desc=f"{method} predict", unit="meas", quiet=quiet
    )
    run = run_predictions(predictor, measurements, h)
    if len(run.t) == 0:
        raise InputError(f"{log}: no prediction could be made (no usable pose)")
    n, m = len(run.t), len(h)
    columns = {
        "t": np.repeat(run.t, m),
        "horizon": np.tile(h, n),
        "x": run.pose[:, :, 0].ravel(),
        "y": run.pose[:, :, 1].ravel(),
        "z": run.pose[:, :, 2].ravel(),
        "heading": run.pose[:, :, 3].ravel(),
        "sx": run.std_xy[:, :, 0].ravel(),
        "sy": run.std_xy[:, :, 1].ravel(),
        **{name: np.repeat(values, m) for name, values in run.calibration.items()},
    }
    write_table(out, columns)
    rejected = predictor.rejections.total()
    click.echo(
        f"{method}: {n} x {m} predictions from {', '.join(sensors)} -> {out}"
        f" ({rejected} measurements rejected: {dict(predictor.rejections) or 'none'})"
    )
