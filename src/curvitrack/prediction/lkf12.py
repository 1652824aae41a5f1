"""Baseline "12D LKF" (Novak et al. 2025, as compared in the CurviTrack paper).

Point-mass kinematics in six degrees of freedom with constant velocity: state
``[x, y, z, roll, pitch, heading, vx, vy, vz, roll_rate, pitch_rate, heading_rate]`` (world
frame ENU; angles [rad], rates [rad/s]), transition ``A = [[I6, dt I6], [0, I6]]``, process noise
a diagonal random walk. It fuses deck poses (AprilTag, UVDAR), GNSS position and the vessel IMU
(roll, pitch, heading and their rates). Its predictions are
straight lines along the current velocity.
"""

from __future__ import annotations

import numpy as np

from curvitrack.geometry import wrap_to_pi
from curvitrack.prediction.base import Array, PosePrediction
from curvitrack.prediction.config import Lkf12Config
from curvitrack.prediction.linear import LinearPredictor


class Lkf12(LinearPredictor[Lkf12Config]):
    """The 12-state constant-velocity LKF baseline."""

    method = "lkf12"
    config_class = Lkf12Config
    positional = 6
    pose_rows = (0, 1, 2, 5)
    imu_rows = (3, 4, 5, 9, 10, 11)

    def __init__(self, config: Lkf12Config | None = None) -> None:
        super().__init__(config or Lkf12Config())

    process_noise_fields = (
        "position_noise", "position_noise", "z_noise", "attitude_noise", "attitude_noise",
        "heading_noise", "velocity_noise", "velocity_noise", "vertical_velocity_noise",
        "attitude_rate_noise", "attitude_rate_noise", "heading_rate_noise",
    )  # fmt: skip

    def _forecast(self, horizons: Array) -> PosePrediction:
        t, x, P = self._require_initialised()
        velocity = np.empty((len(horizons), 4))
        velocity[:] = x[self._rate_index]
        pose = x[self._pose_index] + horizons[:, None] * velocity
        pose[:, 3] = wrap_to_pi(pose[:, 3])
        covariance = self._pose_covariance(P, horizons / self.config.prediction_step_s)
        return PosePrediction(t + horizons, pose, velocity, covariance)
