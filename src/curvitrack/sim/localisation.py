"""The UAV's own localisation error, and the marker seen through it.

A real UAV measures the marker relative to its camera and puts it into the world frame with its
own state estimate. With the estimate's position error e_p and a small attitude error delta
(rotation vector, world frame), the camera's relative measurement r = R^T (p_m - p_c) comes out
in the world frame as::

    p_meas = p_c + e_p + R(delta) R r = p_m + e_p + (R(delta) - I) (p_m - p_c)
           ~ p_m + e_p + delta x (p_m - p_c)

so the attitude error is projected through the camera's distance to the marker, and the marker's
heading is offset by the yaw error delta_z. Both errors are first-order Gauss-Markov processes
(GNSS-class position error, an attitude estimator's slowly wandering error)::

    e_{k+1} = exp(-dt / tau) e_k + sigma sqrt(1 - exp(-2 dt / tau)) w_k,   w_k ~ N(0, I)

per axis, started from their stationary distribution N(0, sigma^2) (Brown and Hwang 2012,
Introduction to Random Signals and Applied Kalman Filtering, 4th ed., sec. 4.2). The UAV's
mission and MPC act on the estimated state: the true position plus e_p, the true heading plus
delta_z (velocity and acceleration estimates are taken as exact). Off by default
(:class:`LocalisationErrorConfig` with zero sigmas).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field
from scipy.signal import lfilter

from curvitrack.configbase import Config
from curvitrack.control.uav_model import POSITION
from curvitrack.geometry import wrap_to_pi
from curvitrack.io.poselog import PoseLog


class LocalisationErrorConfig(Config):
    """The UAV state estimate's errors (each rung's values: docs/simulator.md, the ladder)."""

    position_sigma: float = Field(
        0.0, ge=0.0, description="std of the position error per axis (x, y, z) [m]"
    )
    position_tau: float = Field(30.0, gt=0.0, description="position error time constant [s]")
    attitude_sigma_deg: float = Field(
        0.0, ge=0.0, description="std of the attitude error per axis (roll, pitch, yaw) [deg]"
    )
    attitude_tau: float = Field(5.0, gt=0.0, description="attitude error time constant [s]")
    grid_dt: float = Field(
        0.01, gt=0.0, le=0.1, description="sample step of the error processes offline [s]"
    )

    @property
    def active(self) -> bool:
        """Whether the estimate has any error."""
        return self.position_sigma > 0.0 or self.attitude_sigma_deg > 0.0


def localisation_rng(seed: int) -> np.random.Generator:
    """The generator of a run's localisation errors: its own stream."""
    return np.random.default_rng([int(seed), 0x4C4F43])  # "LOC"


class LocalisationError:
    """The seeded error of the UAV's state estimate, stepped on a clock (the closed loop).

    Attributes:
        position: (3,) position error e_p [m]; attitude: (3,) attitude error delta [rad].
    """

    def __init__(self, config: LocalisationErrorConfig, seed: int) -> None:
        self.config = config
        self._rng = localisation_rng(seed)
        self._sigma_p = config.position_sigma
        self._sigma_a = math.radians(config.attitude_sigma_deg)
        self.position = self._sigma_p * self._rng.standard_normal(3)
        self.attitude = self._sigma_a * self._rng.standard_normal(3)

    def advance(self, dt: float) -> None:
        """Step both processes by ``dt`` [s] (exact discretisation)."""
        c = self.config
        self.position = _gauss_markov_step(
            self.position, self._sigma_p, c.position_tau, dt, self._rng
        )
        self.attitude = _gauss_markov_step(
            self.attitude, self._sigma_a, c.attitude_tau, dt, self._rng
        )

    def estimated_state(self, true_state: ArrayLike) -> NDArray[np.float64]:
        """The UAV's estimate of its (12,) MPC-layout state: position + e_p, heading + delta_z."""
        state = np.array(true_state, dtype=float)
        x, y, z, heading = POSITION  # the layout interleaves position, velocity, acceleration
        state[[x, y, z]] += self.position
        state[heading] = float(wrap_to_pi(state[heading] + self.attitude[2]))
        return state

    def seen(
        self, marker: ArrayLike, heading: float, camera: ArrayLike
    ) -> tuple[NDArray[np.float64], float]:
        """The marker's world position [m] and heading [rad] as the UAV measures them, the
        camera at ``camera`` [m] (module docstring)."""
        position, new_heading = seen_through_estimate(
            np.asarray(marker, dtype=float)[None, :],
            np.array([heading]),
            np.asarray(camera, dtype=float)[None, :],
            self.position[None, :],
            self.attitude[None, :],
        )
        return position[0], float(new_heading[0])


def _gauss_markov_step(value, sigma: float, tau: float, dt: float, rng) -> NDArray[np.float64]:
    if sigma <= 0.0:
        return value
    decay = math.exp(-dt / tau)
    return decay * value + sigma * math.sqrt(1.0 - decay * decay) * rng.standard_normal(3)


def gauss_markov_series(
    sigma: float, tau: float, n: int, dt: float, rng: np.random.Generator
) -> NDArray[np.float64]:
    """(n, 3) samples of a stationary first-order Gauss-Markov process every ``dt`` [s]."""
    if sigma <= 0.0:
        return np.zeros((n, 3))
    decay = math.exp(-dt / tau)
    start = sigma * rng.standard_normal(3)
    noise = sigma * math.sqrt(1.0 - decay * decay) * rng.standard_normal((n, 3))
    noise[0] = start
    return lfilter([1.0], [1.0, -decay], noise, axis=0)


def seen_through_estimate(
    marker: NDArray[np.float64],
    heading: NDArray[np.float64],
    camera: NDArray[np.float64],
    position_error: NDArray[np.float64],
    attitude_error: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Marker positions (n, 3) and headings (n,) seen from cameras at (n, 3) through the
    estimate's errors (n, 3) each: p_m + e_p + (R(delta) - I)(p_m - p_c), heading + delta_z."""
    d = marker - camera
    angle = np.linalg.norm(attitude_error, axis=1)
    safe = np.where(angle > 0.0, angle, 1.0)
    axis = attitude_error / safe[:, None]
    # Rodrigues: R(delta) d - d = sin(a) k x d + (1 - cos a) k x (k x d)
    kxd = np.cross(axis, d)
    turned = np.sin(angle)[:, None] * kxd + (1.0 - np.cos(angle))[:, None] * np.cross(axis, kxd)
    seen = marker + position_error + turned
    return seen, np.asarray(wrap_to_pi(heading + attitude_error[:, 2]), dtype=float)


def offline_errors(
    config: LocalisationErrorConfig, seed: int, span: tuple[float, float], times: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Position and attitude errors (n, 3) at ``times`` [s] inside ``span`` (t0, t1): one UAV
    over a whole run, the processes sampled every ``grid_dt`` from t0 and linearly
    interpolated, so every sensor of the run sees the same errors."""
    times = np.asarray(times, dtype=float)
    rng = localisation_rng(seed)
    start, end = span
    n = math.ceil((end - start) / config.grid_dt) + 2
    grid = start + config.grid_dt * np.arange(n)
    position = gauss_markov_series(
        config.position_sigma, config.position_tau, n, config.grid_dt, rng
    )
    attitude = gauss_markov_series(
        math.radians(config.attitude_sigma_deg), config.attitude_tau, n, config.grid_dt, rng
    )

    def at(series: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.column_stack([np.interp(times, grid, series[:, i]) for i in range(3)])

    return at(position), at(attitude)


def localise_pose_log(
    log: PoseLog,
    camera: NDArray[np.float64],
    config: LocalisationErrorConfig,
    seed: int,
    span: tuple[float, float],
) -> PoseLog:
    """A camera sensor's pose log as the UAV reports it in the world frame: every row seen
    through the estimate's errors at its sample time (:func:`seen_through_estimate`), the
    camera at ``camera`` (n, 3) [m] then. Extras are kept."""
    if not config.active or len(log) == 0:
        return log
    position_error, attitude_error = offline_errors(config, seed, span, log.t)
    marker = np.column_stack([log.x, log.y, log.z])
    seen, heading = seen_through_estimate(
        marker, log.heading, camera, position_error, attitude_error
    )
    return PoseLog(
        t=log.t, x=seen[:, 0], y=seen[:, 1], z=seen[:, 2], heading=heading, extras=log.extras
    )
