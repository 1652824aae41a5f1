"""Linear Kalman predictors whose state is ``[positions..., rates...]`` (CurviTrack, 12D LKF).

The state holds ``n`` positional components (x, y, z, angles) followed by their ``n`` rates, so the
transition is ``A = [[I, dt I], [0, I]]`` (the paper's A for CurviTrack) and every measurement
selects state components. Subclasses name where x, y, z, heading and each sensor's quantities sit,
and give the continuous process-noise intensity matrix.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from curvitrack.geometry import wrap_to_pi
from curvitrack.prediction.base import Array, ConfigT, Predictor
from curvitrack.prediction.kalman import (
    constant_velocity_pose_covariance,
    covariance_time_update,
    selected_update,
)
from curvitrack.prediction.measurements import (
    SENSOR_TYPES,
    ImuMeasurement,
    Measurement,
    PoseMeasurement,
    PositionMeasurement,
)

#: how many (A, Q) pairs a filter keeps (LinearPredictor._transition); irregular stamps beyond
#: that start the cache again
_CACHED_TRANSITIONS = 16


class LinearPredictor(Predictor[ConfigT]):
    """Shared time and measurement updates of the linear filters (see module docstring)."""

    #: number of positional components n (state dimension 2 n).
    positional: ClassVar[int]
    #: state indices of x, y, z, heading.
    pose_rows: ClassVar[tuple[int, int, int, int]]
    #: state indices of the IMU's roll, pitch, heading and their rates (None: no IMU).
    imu_rows: ClassVar[tuple[int, ...] | None] = None
    #: per state (2n), the config field of its process-noise standard deviation
    process_noise_fields: ClassVar[tuple[str, ...]]

    def __init__(self, config: ConfigT) -> None:
        super().__init__(config)
        n = self.positional
        self._shift = np.zeros((2 * n, 2 * n))
        self._shift[np.arange(n), np.arange(n, 2 * n)] = 1.0
        self._noise_rate = self._noise_intensity()
        # Forecast constants: where the pose / pose-rate blocks of P sit, and those blocks of the
        # process noise of one prediction step.
        pose = list(self.pose_rows)
        rates = [row + n for row in pose]
        self._pose_index = np.array(pose)
        self._rate_index = np.array(rates)
        self._pose_blocks = (_block(pose, pose), _block(pose, rates), _block(rates, rates))
        step_noise = self._noise_rate * config.prediction_step_s
        self._step_noise_pp = step_noise[self._pose_blocks[0]]
        self._step_noise_vv = step_noise[self._pose_blocks[2]]
        # A(0), Q(0) until the first time update (dt >= 0 never matches the -1 s sentinel)
        #: A(dt), Q(dt) by dt in microseconds (_transition)
        self._transitions: dict[int, tuple[Array, Array]] = {}
        rows = {
            PoseMeasurement: (_as_rows(self.pose_rows), 3),
            PositionMeasurement: (_as_rows(self.pose_rows[:3]), None),
        }
        if self.imu_rows is not None:
            rows[ImuMeasurement] = (np.array(self.imu_rows), 2)
        noise = config.noise
        #: per sensor: measured state rows, index of the angle within z (or None), R, gate.
        self._models: dict[str, tuple[slice | np.ndarray, int | None, Array, float]] = {}
        for sensor in config.sensors:
            if sensor in ("apriltag", "uvdar"):
                n_ = getattr(noise, sensor)
                std = [n_.position_std, n_.position_std, n_.z_std, n_.heading_std]
            elif sensor == "gnss":
                std = [noise.gnss.position_std, noise.gnss.position_std, noise.gnss.z_std]
            else:
                imu = noise.imu
                std = [imu.attitude_std, imu.attitude_std, imu.heading_std] + [imu.rate_std] * 3
            measured, angle = rows[SENSOR_TYPES[sensor]]
            self._models[sensor] = (
                measured,
                angle,
                np.diag(np.square(std)),
                self._threshold(len(std)),
            )

    def _noise_intensity(self) -> Array:
        """Continuous process-noise intensity (variance per second), shape (2n, 2n): the
        squares of the :attr:`process_noise_fields` on the diagonal."""
        std = [getattr(self.config, name) for name in self.process_noise_fields]
        return np.diag(np.square(std))

    def _transition(self, dt: float) -> tuple[Array, Array]:
        """``A(dt)`` and ``Q(dt) = intensity dt``, cached for the few dt that recur (a camera
        at 30 Hz on a 40 Hz clock alternates between two).

        Sensor stamps jitter in their last bits, so dt is matched to the microsecond: the cached
        matrices then differ from the exact ones by less than 1e-6 s of motion.
        """
        key = round(dt * 1e6)
        cached = self._transitions.get(key)
        if cached is None:
            if len(self._transitions) >= _CACHED_TRANSITIONS:
                self._transitions.clear()
            cached = np.eye(len(self._shift)) + dt * self._shift, self._noise_rate * dt
            self._transitions[key] = cached
        return cached

    def _propagate(self, x: Array, P: Array, dt: float) -> tuple[Array, Array]:
        if dt == 0.0:
            return x, P
        A, Q = self._transition(dt)
        return self._mean_step(x, A, dt), covariance_time_update(P, A, Q)

    def _mean_step(self, x: Array, A: Array, dt: float) -> Array:
        """Mean time update; the plain constant-velocity model by default."""
        return A.dot(x)

    def _correct(self, x: Array, P: Array, measurement: Measurement) -> tuple[Array, Array] | float:
        result = self._correct_with_distance(x, P, measurement)
        return result if isinstance(result, float) else result[:2]

    def _correct_with_distance(
        self, x: Array, P: Array, measurement: Measurement
    ) -> tuple[Array, Array, float] | float:
        """The update's new ``(x, P, d^2)``, or ``d^2`` alone when the gate rejects it."""
        rows, angle, R, threshold = self._models[measurement.sensor]
        z = np.array(measurement.values())
        result = selected_update(x, P, z, rows, R, threshold, angle)
        if isinstance(result, float):
            return result
        x_new = result[0]
        heading = self.pose_rows[3]
        if not -math.pi <= x_new[heading] < math.pi:
            x_new[heading] = wrap_to_pi(x_new[heading])
        return result

    def _initial_state(self, pose: PoseMeasurement) -> tuple[Array, Array]:
        n = self.positional
        config = self.config
        x = np.zeros(2 * n)
        x[list(self.pose_rows)] = pose.values()
        std = np.empty(2 * n)
        std[:n] = config.initial_attitude_std
        std[n:] = config.initial_attitude_rate_std
        std[list(self.pose_rows)] = np.sqrt(np.diag(self._models[pose.sensor][2]))
        velocity_rows = [row + n for row in self.pose_rows]
        std[velocity_rows[:3]] = config.initial_velocity_std
        std[velocity_rows[3]] = config.initial_heading_rate_std
        return x, np.diag(std**2)

    def _pose_covariance(self, P: Array, steps: Array) -> Array:
        """Covariance of (x, y, z, heading) after ``steps`` (fractional) prediction steps.

        The closed form of iterating ``P <- A P A^T + Q`` at ``prediction_step_s``
        (:func:`~curvitrack.prediction.kalman.constant_velocity_pose_covariance`); shape
        (len(steps), 4, 4).
        """
        pp, pv, vv = self._pose_blocks
        return constant_velocity_pose_covariance(
            P[pp],
            P[pv],
            P[vv],
            self._step_noise_pp,
            self._step_noise_vv,
            self.config.prediction_step_s,
            steps,
        )


def _as_rows(rows: tuple[int, ...]) -> slice | np.ndarray:
    """A slice when the rows are contiguous (cheaper indexing), else an index array."""
    if list(rows) == list(range(rows[0], rows[0] + len(rows))):
        return slice(rows[0], rows[0] + len(rows))
    return np.array(rows)


def _block(rows: list[int], columns: list[int]) -> tuple[slice, slice] | tuple[np.ndarray, ...]:
    """Index of the ``rows`` x ``columns`` block of a matrix: slices (a view) when contiguous."""
    rows_index, columns_index = _as_rows(tuple(rows)), _as_rows(tuple(columns))
    if isinstance(rows_index, slice) and isinstance(columns_index, slice):
        return rows_index, columns_index
    return np.ix_(rows, columns)
