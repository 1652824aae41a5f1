"""Predictors on recorded vessel logs, and how far real hulls break the drag model's assumption.

Every method runs on the pose log alone (no other sensor was recorded), scored against the log's
own later poses, with the same measurement noise estimated from the log
(:func:`estimate_pose_noise`). CurviTrack assumes the velocity follows the hull: the velocity
component across the hull decays (Ky/m). Currents, wind, leeway in turns and a heading sensor
that is not aligned with the hull (antenna baseline) all show up as a *sideslip*
beta = course over ground - heading.
:func:`sideslip` measures it; :func:`run_realdata_study` also scores CurviTrack with the log's
steady sideslip removed from the heading (``curvitrack-crab``: the calibration a user would do),
which shows how much of CurviTrack's error the steady part causes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from curvitrack.errors import InputError
from curvitrack.geometry import angle_difference
from curvitrack.io.poselog import PoseLog, read_pose_log
from curvitrack.prediction.config import MeasurementNoise, PoseNoise
from curvitrack.prediction.registry import BUILT_IN, make_predictor, method_config
from curvitrack.prediction.streams import pose_measurements
from curvitrack.studies.prediction_metrics import ErrorStats, evaluate


@dataclass(frozen=True)
class Sideslip:
    """Sideslip beta = course over ground - heading [deg] while faster than ``min_speed``."""

    median_deg: float  # the steady part (offset, current, leeway)
    spread_deg: float  # median |beta - median|: the part that changes
    p90_abs_deg: float
    samples: int


def course_over_ground(log: PoseLog, span_s: float = 1.0) -> tuple[NDArray, NDArray]:
    """Course [rad] and speed [m/s] from positions ``span_s`` apart (central differences)."""
    if len(log) < 3:
        raise InputError("a log needs at least three poses for its course over ground")
    k = max(1, round(0.5 * span_s / float(np.median(np.diff(log.t)))))
    n = len(log)
    lo, hi = np.clip(np.arange(n) - k, 0, n - 1), np.clip(np.arange(n) + k, 0, n - 1)
    dt = log.t[hi] - log.t[lo]
    vx, vy = (log.x[hi] - log.x[lo]) / dt, (log.y[hi] - log.y[lo]) / dt
    return np.arctan2(vy, vx), np.hypot(vx, vy)


#: Chords for the course over ground are at least this many position print steps long [-], so
#: that rounded positions (KVLCC2: 10 m steps) give the course within ~3 deg.
CHORD_PER_RESOLUTION = 20.0


def sideslip(log: PoseLog, min_speed: float = 0.5) -> Sideslip:
    """Statistics of the sideslip angle where the speed over ground exceeds ``min_speed`` [m/s].

    The course comes from 1 s chords, longer where the log says its positions are rounded
    (``position_resolution`` column): at least :data:`CHORD_PER_RESOLUTION` print steps.
    """
    span = 1.0
    resolution = log.extras.get("position_resolution")
    if resolution is not None:
        _, speed = course_over_ground(log)
        typical = float(np.median(speed[speed > min_speed])) if np.any(speed > min_speed) else 0.0
        if typical > 0.0:
            span = max(span, CHORD_PER_RESOLUTION * float(np.median(resolution)) / typical)
    course, speed = course_over_ground(log, span)
    beta = np.degrees(np.asarray(angle_difference(course, log.heading)))[speed > min_speed]
    if len(beta) == 0:
        return Sideslip(math.nan, math.nan, math.nan, 0)
    centre = float(
        np.degrees(math.atan2(np.sin(np.radians(beta)).mean(), np.cos(np.radians(beta)).mean()))
    )
    deviation = np.abs(np.asarray(angle_difference(np.radians(beta), math.radians(centre))))
    return Sideslip(
        centre,
        float(np.degrees(np.median(deviation))),
        float(np.percentile(np.abs(beta), 90)),
        len(beta),
    )


def with_heading_offset(log: PoseLog, offset_deg: float) -> PoseLog:
    """The log with ``offset_deg`` added to every heading (a constant crab or antenna offset)."""
    return PoseLog(
        t=log.t, x=log.x, y=log.y, z=log.z, heading=log.heading + math.radians(offset_deg)
    )


def estimate_pose_noise(log: PoseLog) -> PoseNoise:
    """Pose noise of a recorded log from its second differences (robust, conservative).

    For white noise sigma on a smooth track, ``p(i+1) - 2 p(i) + p(i-1)`` has the std
    ``sqrt(6) sigma``; the median absolute value (x 1.4826 for a normal std) is robust to
    manoeuvres, and the track's own acceleration can only make the estimate larger. Every method
    gets this same noise instead of the AprilTag defaults (1 cm), which no GNSS log meets. A log
    with a ``position_resolution`` column [m] (printed positions rounded to that step) gets at
    least the RMS rounding noise.
    """

    def sigma(values: NDArray) -> float:
        second = values[2:] - 2.0 * values[1:-1] + values[:-2]
        return float(1.4826 * np.median(np.abs(second)) / math.sqrt(6.0))

    heading = np.unwrap(log.heading)
    position = max(sigma(log.x), sigma(log.y), 1e-3)
    resolution = log.extras.get("position_resolution")
    if resolution is not None:
        # Rounding to a step q is uniform noise of std q / sqrt(12); a staircase of flat runs has
        # zero second differences, so the estimate above cannot see it (KVLCC2: 1-10 m steps).
        position = max(position, float(np.sqrt(np.mean(resolution**2) / 12.0)))
    return PoseNoise(
        position_std=position,
        z_std=max(sigma(log.z), 1e-3),
        heading_std=max(sigma(heading), math.radians(0.1)),
    )


def score_log(
    log: PoseLog,
    methods,
    horizons,
    warmup_s: float,
    every_s: float = 0.0,
    overrides: dict[str, dict] | None = None,
) -> dict[str, dict[float, ErrorStats]]:
    """Each method on the pose log alone; plus ``curvitrack-crab`` (steady sideslip removed).

    ``overrides`` maps a method to config fields replacing its tuned defaults (e.g. a vessel's
    own ``lateral_drag_per_s`` for CurviTrack); ``curvitrack-crab`` takes CurviTrack's.
    """
    results = {}
    overrides = overrides or {}
    noise = MeasurementNoise(apriltag=estimate_pose_noise(log))

    def config(method: str):
        return method_config(method, ("apriltag",), noise=noise, **overrides.get(method, {}))

    for method in methods:
        predictor = make_predictor(method, config(method))
        results[method] = evaluate(
            predictor, pose_measurements(log), log, horizons, warmup_s=warmup_s, every_s=every_s
        )
    slip = sideslip(log)
    if "curvitrack" in methods and slip.samples:
        corrected = with_heading_offset(log, slip.median_deg)
        predictor = make_predictor("curvitrack", config("curvitrack"))
        results["curvitrack-crab"] = evaluate(
            predictor,
            pose_measurements(corrected),
            log,
            horizons,
            warmup_s=warmup_s,
            every_s=every_s,
        )
    return results


def run_realdata_study(
    logs: list[Path],
    horizons,
    warmup_s: float,
    every_s: float = 0.0,
    methods=BUILT_IN,
    overrides: dict[str, dict] | None = None,
) -> dict[str, dict]:
    """log name -> {"sideslip": Sideslip, "stats": method -> horizon -> ErrorStats}.

    ``every_s`` thins the scored issue times (see :func:`run_predictions`); ``overrides`` as in
    :func:`score_log`; a progress bar counts the logs (on stderr).
    """
    out = {}
    for path in tqdm(logs, desc="real logs", unit="log", disable=len(logs) < 2):
        log = read_pose_log(path)
        out[path.stem] = {
            "sideslip": sideslip(log),
            "stats": score_log(log, methods, horizons, warmup_s, every_s, overrides),
        }
    return out
