"""Measurement streams from logs: what the predictors are fed, in arrival order.

A pose log (``t,x,y,z,heading`` plus an optional ``t_received`` column) or a sensor folder
written by ``curvitrack simulate`` (``apriltag.csv``, ``uvdar.csv``, ``gnss.csv``, ``imu.csv``, see
:mod:`curvitrack.io.sensor_logs`) becomes one list of measurements sorted by arrival time.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from curvitrack.errors import InputError
from curvitrack.io.poselog import PoseLog
from curvitrack.io.sensor_logs import SensorLog
from curvitrack.prediction.measurements import (
    ImuMeasurement,
    Measurement,
    PoseMeasurement,
    PositionMeasurement,
    arrival_time,
)


def pose_measurements(log: PoseLog, sensor: str = "apriltag") -> list[PoseMeasurement]:
    """One pose measurement per row; ``t_received`` is taken from the log's extra column if any."""
    received = log.extras.get("t_received")
    rows = zip(
        log.t.tolist(),
        log.x.tolist(),
        log.y.tolist(),
        log.z.tolist(),
        log.heading.tolist(),
        strict=True,
    )
    if received is None:
        return [PoseMeasurement(t, x, y, z, h, sensor) for t, x, y, z, h in rows]
    return [
        PoseMeasurement(t, x, y, z, h, sensor, r)
        for (t, x, y, z, h), r in zip(rows, received.tolist(), strict=True)
    ]


def sensor_measurements(log: SensorLog) -> list[Measurement]:
    """GNSS or IMU rows of a sensor log as measurements."""
    c = log.columns
    received = c["t_received"].tolist()
    if log.kind == "gnss":
        return [
            PositionMeasurement(t, x, y, z, "gnss", r)
            for t, x, y, z, r in zip(
                c["t"].tolist(),
                c["x"].tolist(),
                c["y"].tolist(),
                c["z"].tolist(),
                received,
                strict=True,
            )
        ]
    names = ("t", "roll", "pitch", "heading", "roll_rate", "pitch_rate", "heading_rate")
    return [
        ImuMeasurement(t, roll, pitch, heading, roll_rate, pitch_rate, heading_rate, "imu", r)
        for t, roll, pitch, heading, roll_rate, pitch_rate, heading_rate, r in zip(
            *(c[name].tolist() for name in names), received, strict=True
        )
    ]


def merge_by_arrival(
    logs: Mapping[str, PoseLog | SensorLog], sensors: Iterable[str]
) -> list[Measurement]:
    """Measurements of the chosen ``sensors`` from ``logs``, sorted by arrival time (stable)."""
    missing = [name for name in sensors if name not in logs]
    if missing:
        raise InputError(
            f"no log for sensor(s) {', '.join(missing)}; available: {', '.join(logs) or 'none'}"
        )
    stream: list[Measurement] = []
    for name in sensors:
        log = logs[name]
        stream += (
            pose_measurements(log, name) if isinstance(log, PoseLog) else sensor_measurements(log)
        )
    order = np.argsort([arrival_time(m) for m in stream], kind="stable")
    return [stream[i] for i in order]
