"""Prediction errors the way the paper's Table I reports them.

A predictor is run over a measurement stream in arrival order; at each *issue* time (a pose of
the reference sensor, AprilTag by default) it has seen only the measurements that arrived by then
(no ground truth, nothing later) and predicts the pose ``h`` seconds after that pose's stamp. The
xy error against the truth (interpolated at ``t + h``) is collected per horizon; predictions issued
before the warm-up ends or whose target time lies beyond the truth are left out.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.configbase import require_finite
from curvitrack.errors import InputError
from curvitrack.io.poselog import PoseLog
from curvitrack.prediction.base import Predictor
from curvitrack.prediction.curvitrack_lkf import CurviTrack
from curvitrack.prediction.measurements import Measurement, PoseMeasurement


@dataclass(frozen=True)
class ErrorStats:
    """xy prediction error at one horizon [m]: mean, max, standard deviation, sample count."""

    mean: float
    max: float
    std: float
    count: int

    def as_dict(self) -> dict[str, float | int]:
        return asdict(self)


@dataclass
class PredictionRun:
    """Predictions issued over a stream: issue times (N,), horizons (H,), poses (N, H, 4),
    xy standard deviations (N, H, 2), and per issue time what a self-calibrating predictor used
    (``calibration``: name -> (N,), e.g. CurviTrack's ``lateral_drag_per_s`` and ``noise_scale``;
    empty for the others)."""

    t: NDArray[np.float64]
    horizons: NDArray[np.float64]
    pose: NDArray[np.float64]
    std_xy: NDArray[np.float64]
    calibration: dict[str, NDArray[np.float64]] = field(default_factory=dict)


#: calibration fields that ``run_predictions`` records per issue time (and ``predict`` writes).
CALIBRATION_COLUMNS = ("lateral_drag_per_s", "crab_rad", "noise_scale")


def parse_horizons(text: str | Sequence[float]) -> NDArray[np.float64]:
    """Horizons [s] from ``"1,2"`` or a sequence; each finite and > 0."""
    items = text.split(",") if isinstance(text, str) else list(text)
    values = [require_finite("horizon", item, positive=True) for item in items if str(item).strip()]
    if not values:
        raise InputError("give at least one horizon, e.g. --horizons 1,2")
    return np.array(values)


def run_predictions(
    predictor: Predictor,
    stream: Iterable[Measurement],
    horizons: ArrayLike,
    *,
    issue_sensor: str = "apriltag",
    every_s: float = 0.0,
) -> PredictionRun:
    """Feed ``stream`` (arrival order) and predict after every pose of ``issue_sensor``.

    ``every_s`` > 0 thins the issue times to at most one per ``every_s`` seconds (cheaper for the
    UKF; the filter still takes every measurement).
    """
    h = np.asarray(horizons, dtype=float)
    times, poses, stds, calibrations = [], [], [], []
    # CurviTrack is the one predictor with a calibration to record
    next_issue = -math.inf
    for measurement in stream:
        predictor.update(measurement)
        if (
            measurement.sensor != issue_sensor
            or type(measurement) is not PoseMeasurement
            or not predictor.initialised
            or measurement.t < next_issue
            or measurement.t + h.min() < predictor.t  # a later sensor already moved the filter on
        ):
            continue
        prediction = predictor.predict_at(measurement.t + h)
        times.append(measurement.t)
        poses.append(prediction.pose)
        stds.append(prediction.std_xy())
        if isinstance(predictor, CurviTrack):
            calibrations.append(predictor.calibration)
        next_issue = measurement.t + every_s
    if not times:
        return PredictionRun(np.empty(0), h, np.empty((0, len(h), 4)), np.empty((0, len(h), 2)))
    columns = {}
    if calibrations:
        names = [f.name for f in fields(calibrations[0]) if f.name in CALIBRATION_COLUMNS]
        columns = {name: np.array([getattr(c, name) for c in calibrations]) for name in names}
    return PredictionRun(np.array(times), h, np.array(poses), np.array(stds), columns)


def xy_errors(run: PredictionRun, truth: PoseLog, warmup_s: float) -> list[NDArray[np.float64]]:
    """Per horizon, the xy errors [m] of the predictions issued after the warm-up."""
    if len(truth) < 2:
        raise InputError("the truth needs at least two poses")
    start = truth.t[0] + warmup_s
    errors = []
    for j, horizon in enumerate(run.horizons):
        target = run.t + horizon
        keep = (run.t >= start) & (target <= truth.t[-1])
        tx = np.interp(target[keep], truth.t, truth.x)
        ty = np.interp(target[keep], truth.t, truth.y)
        errors.append(np.hypot(run.pose[keep, j, 0] - tx, run.pose[keep, j, 1] - ty))
    return errors


def error_stats(errors: NDArray[np.float64]) -> ErrorStats:
    """Mean, max and (population) standard deviation of errors; NaN-free (count 0 gives zeros)."""
    if len(errors) == 0:
        return ErrorStats(0.0, 0.0, 0.0, 0)
    return ErrorStats(
        float(np.mean(errors)), float(np.max(errors)), float(np.std(errors)), len(errors)
    )


def evaluate(
    predictor: Predictor,
    stream: Iterable[Measurement],
    truth: PoseLog,
    horizons: ArrayLike,
    *,
    warmup_s: float,
    every_s: float = 0.0,
) -> dict[float, ErrorStats]:
    """Table I statistics per horizon for one predictor on one stream."""
    run = run_predictions(predictor, stream, horizons, every_s=every_s)
    return {
        float(h): error_stats(e)
        for h, e in zip(run.horizons, xy_errors(run, truth, warmup_s), strict=True)
    }
