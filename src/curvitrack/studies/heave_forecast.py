"""Deck heave forecasts scored against the truth: the heave predictor beside CurviTrack's own z.

What the autopilot's deck forecast takes for the deck height z [m] and its rate vz [m/s]: the
heave predictor (:class:`~curvitrack.prediction.heave.HeavePredictor`, Gupta et al. 2022) or,
switched off, the USV predictor's own z (CurviTrack: constant vertical velocity). For one
simulated run (``curvitrack simulate``: truth.csv with vz, and a pose sensor log), both are fed
the sensor's poses in time order; every ``every`` seconds after ``warmup`` each forecasts z and vz
``horizons`` seconds ahead of the tick, scored by the mean absolute error against the truth
(interpolated). Used to choose ``HeaveConfig``'s defaults on runs that are not the chase study's
(docs/prediction.md, "Heave").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from curvitrack.errors import InputError
from curvitrack.io.poselog import PoseLog
from curvitrack.prediction.config import HeaveConfig
from curvitrack.prediction.curvitrack_lkf import CurviTrack
from curvitrack.prediction.heave import HeavePredictor
from curvitrack.prediction.measurements import PoseMeasurement

#: the name of CurviTrack's own z in the results
CURVITRACK_Z = "curvitrack-z"


@dataclass(frozen=True)
class HeaveErrors:
    """Mean absolute errors [m], [m/s] per horizon (the ``horizons`` order) and the sample count."""

    z: NDArray[np.float64]
    vz: NDArray[np.float64]
    count: int


def score_heave_forecasts(
    truth: PoseLog,
    poses: PoseLog,
    configs: Mapping[str, HeaveConfig],
    horizons: NDArray[np.float64],
    *,
    warmup: float = 25.0,
    every: float = 0.05,
) -> dict[str, HeaveErrors]:
    """Errors of each heave predictor config and of CurviTrack's z (module docstring).

    Raises:
        InputError: a truth log without ``vz``, or nothing to score (warm-up beyond the poses).
    """
    if "vz" not in truth.extras:
        raise InputError("the truth log has no vz column (a truth.csv of curvitrack simulate)")
    predictors = {name: HeavePredictor(config) for name, config in configs.items()}
    curvitrack = CurviTrack()
    errors: dict[str, list[NDArray[np.float64]]] = {name: [] for name in (*configs, CURVITRACK_Z)}
    next_tick = poses.t[0] + warmup
    for t, x, y, z, heading in zip(poses.t, poses.x, poses.y, poses.z, poses.heading, strict=True):
        curvitrack.update(PoseMeasurement(t, x, y, z, heading))
        for predictor in predictors.values():
            predictor.update(t, z)
        if t < next_tick or not curvitrack.initialised:
            continue
        next_tick = t + every
        times = t + horizons
        z_true = np.interp(times, truth.t, truth.z)
        vz_true = np.interp(times, truth.t, truth.extras["vz"])
        for name, predictor in predictors.items():
            heave = predictor.predict(times - predictor.t)
            errors[name].append(np.abs(np.stack((heave.z - z_true, heave.vz - vz_true))))
        pose = curvitrack.predict_at(times)
        own = np.stack((pose.pose[:, 2] - z_true, pose.velocity[:, 2] - vz_true))
        errors[CURVITRACK_Z].append(np.abs(own))
    if not errors[CURVITRACK_Z]:
        raise InputError(f"nothing to score: the poses end before the {warmup:g} s warm-up")
    result = {}
    for name, rows in errors.items():
        stacked = np.array(rows)  # (ticks, 2, horizons)
        result[name] = HeaveErrors(stacked[:, 0].mean(0), stacked[:, 1].mean(0), len(rows))
    return result
