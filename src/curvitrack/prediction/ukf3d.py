"""Baseline "3D UKF" (Novak et al. 2025, as compared in the CurviTrack paper).

Unscented Kalman filter on a Fossen-style vessel model. State (15):

    [x, y, heading, u, v, r, X, Y, N, z, roll, pitch, w, p, q]

x, y [m] world frame ENU, heading [rad]; u, v [m/s] surge / sway and r [rad/s] yaw rate in the
body frame; X, Y [N] and N [N m] the unknown propulsion as random-walk generalised forces; z [m]
deck heave, roll, pitch [rad] and their rates w [m/s], p, q [rad/s].

Planar dynamics (Fossen 2011, 3-DOF manoeuvring model, no offset of the centre of gravity):

    M nu' + C(nu) nu + D(nu) nu = tau,  M = diag(m - X_udot, m - Y_vdot, Iz - N_rdot)
    C(nu) nu = [-m22 v r, m11 u r, (m22 - m11) u v]
    D(nu) nu = [(Xu + Xuu |u|) u, (Yv + Yvv |v|) v, (Nr + Nrr |r|) r]

Vertical: heave, roll and pitch are mass-spring-dampers with hydrostatic restoring. The vessel
parameters are this filter's own config (:class:`~curvitrack.prediction.config.UkfVesselModel`).

All four sensors measure state components directly (pose: x, y, z, heading; GNSS: x, y, z; IMU:
roll, pitch, heading and their rates taken as p, q, r for small roll and pitch), so the unscented
transform of the measurement equals the linear update and the filter uses
:func:`~curvitrack.prediction.kalman.selected_update`; the unscented transform carries the
nonlinear time update and the forecast (sigma points redrawn at every forecast step).

The model is evaluated for all 31 sigma points at once, as ``dX = L X`` (every linear term: yaw
kinematics, propulsion and linear damping over the inertia, the vertical mass-spring-dampers)
plus the nonlinear terms (planar kinematics, Coriolis, quadratic damping).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dpotrf

from curvitrack.geometry import wrap_to_pi
from curvitrack.prediction.base import Array, PosePrediction, Predictor, grid_steps
from curvitrack.prediction.config import Ukf3dConfig
from curvitrack.prediction.kalman import selected_update
from curvitrack.prediction.measurements import (
    Measurement,
    PoseMeasurement,
)

DIMENSION = 15
HEADING = 2
POSE_ROWS = np.array([0, 1, 9, 2])
POSE_BLOCK = np.ix_(POSE_ROWS, POSE_ROWS)
# (v r, u r, u v): the products of (u, v, r) in the Coriolis terms of surge, sway and yaw.
CORIOLIS_LEFT, CORIOLIS_RIGHT = np.array([1, 0, 0]), np.array([2, 2, 1])


class Ukf3d(Predictor[Ukf3dConfig]):
    """The 3D UKF baseline on a Fossen 3-DOF vessel model plus heave / roll / pitch."""

    method = "ukf3d"
    config_class = Ukf3dConfig

    def __init__(self, config: Ukf3dConfig | None = None) -> None:
        super().__init__(config or Ukf3dConfig())
        c = self.config
        n = DIMENSION
        lam = c.alpha**2 * (n + c.kappa) - n
        if n + lam <= 0:
            raise ValueError("Ukf3dConfig: alpha^2 (n + kappa) must be > 0")
        # Sigma points are x + root @ offsets: x, x + spread root_j, x - spread root_j.
        spread = math.sqrt(n + lam)
        self._sigma_offsets = np.concatenate(
            (np.zeros((n, 1)), spread * np.eye(n), -spread * np.eye(n)), axis=1
        )
        self._wm = np.full(2 * n + 1, 0.5 / (n + lam))
        self._wm[0] = lam / (n + lam)
        self._wc = self._wm.copy()
        self._wc[0] += 1.0 - c.alpha**2 + c.beta
        std = [
            c.position_noise, c.position_noise, c.heading_noise,
            c.velocity_noise, c.velocity_noise, c.yaw_rate_noise,
            c.force_noise, c.force_noise, c.moment_noise,
            *[c.vertical_noise] * 3, *[c.vertical_rate_noise] * 3,
        ]  # fmt: skip
        self._noise_rate = np.diag(np.square(std))
        noise = c.noise
        imu = noise.imu
        #: per sensor: measured state rows, index of the angle within z (or None), R, gate.
        self._measurement = {
            "apriltag": (POSE_ROWS, 3, _pose_R(noise.apriltag), self._threshold(4)),
            "uvdar": (POSE_ROWS, 3, _pose_R(noise.uvdar), self._threshold(4)),
            "gnss": (
                POSE_ROWS[:3], None,
                np.diag([noise.gnss.position_std**2] * 2 + [noise.gnss.z_std**2]),
                self._threshold(3),
            ),
            "imu": (
                np.array([10, 11, 2, 13, 14, 5]), 2,
                np.diag(np.square(
                    [imu.attitude_std, imu.attitude_std, imu.heading_std] + [imu.rate_std] * 3
                )),
                self._threshold(6),
            ),
        }  # fmt: skip
        v = c.vessel
        m11 = v.mass + v.added_mass_surge
        m22 = v.mass + v.added_mass_sway
        m33 = v.yaw_inertia + v.added_mass_yaw
        # The linear terms of the model (see _derivative): dX = L X + nonlinear terms.
        L = np.zeros((n, n))
        L[2, 5] = 1.0  # heading' = r
        L[3, 6], L[3, 3] = 1.0 / m11, -v.damping_surge / m11
        L[4, 7], L[4, 4] = 1.0 / m22, -v.damping_sway / m22
        L[5, 8], L[5, 5] = 1.0 / m33, -v.damping_yaw / m33
        L[9, 12] = L[10, 13] = L[11, 14] = 1.0  # z' = w, roll' = p, pitch' = q
        L[12, 9], L[12, 12] = -v.heave_stiffness / v.mass, -v.heave_damping / v.mass
        L[13, 10] = -v.roll_stiffness / v.roll_inertia
        L[13, 13] = -v.roll_damping / v.roll_inertia
        L[14, 11] = -v.pitch_stiffness / v.pitch_inertia
        L[14, 14] = -v.pitch_damping / v.pitch_inertia
        self._linear = L
        # Coriolis coefficients of (v r, u r, u v) and quadratic damping of (u, v, r), both over
        # the inertia.
        self._coriolis = np.array([[m22 / m11], [-m11 / m22], [-(m22 - m11) / m33]])
        self._quadratic_damping = np.array([
            [v.damping_surge_quadratic / m11],
            [v.damping_sway_quadratic / m22],
            [v.damping_yaw_quadratic / m33],
        ])  # fmt: skip

    # ------------------------------------------------------------------ model
    def _derivative(self, X: Array) -> Array:
        """Time derivative of the state for sigma points in the columns of ``X`` (15, m).

        The module docstring's equations, split as ``L X`` (the linear terms) plus
        ``x' = u cos psi - v sin psi``, ``y' = u sin psi + v cos psi`` and, for (u, v, r),
        ``M^-1 (-C(nu) nu - D_quadratic |nu| nu)``.
        """
        dX = self._linear.dot(X)
        psi, u, sway = X[2], X[3], X[4]
        c, s = np.cos(psi), np.sin(psi)
        dX[0] = u * c - sway * s
        dX[1] = u * s + sway * c
        nu = X[3:6]
        dX[3:6] += self._coriolis * (nu[CORIOLIS_LEFT] * nu[CORIOLIS_RIGHT]) - (
            self._quadratic_damping * (np.abs(nu) * nu)
        )
        return dX

    def _integrate(self, X: Array, dt: float) -> Array:
        """Heun (RK2) steps of at most ``integration_step_s`` over ``dt`` seconds."""
        n_sub = max(1, math.ceil(dt / self.config.integration_step_s - 1e-9))
        h = dt / n_sub
        for _ in range(n_sub):
            k1 = self._derivative(X)
            k2 = self._derivative(X + h * k1)
            X = X + (0.5 * h) * (k1 + k2)
        return X

    def _unscented_step(self, x: Array, P: Array, dt: float) -> tuple[Array, Array]:
        """Unscented time update over ``dt``: sigma points through the model, plus Q dt."""
        sigma = self._integrate(x[:, None] + _cholesky(P).dot(self._sigma_offsets), dt)
        mean = sigma.dot(self._wm)
        deviation = sigma - mean[:, None]
        P_new = (deviation * self._wc).dot(deviation.T) + self._noise_rate * dt
        return mean, P_new

    # ------------------------------------------------------------------ filter
    def _initial_state(self, pose: PoseMeasurement) -> tuple[Array, Array]:
        c = self.config
        x = np.zeros(DIMENSION)
        x[POSE_ROWS] = pose.values()
        R = self._measurement[pose.sensor][2]
        std = np.array([
            0.0, 0.0, 0.0,
            c.initial_velocity_std, c.initial_velocity_std, c.initial_heading_rate_std,
            c.initial_force_std, c.initial_force_std, c.initial_moment_std,
            0.0, c.initial_attitude_std, c.initial_attitude_std,
            c.initial_velocity_std, c.initial_attitude_rate_std, c.initial_attitude_rate_std,
        ])  # fmt: skip
        std[POSE_ROWS] = np.sqrt(np.diag(R))
        return x, np.diag(std**2)

    def _propagate(self, x: Array, P: Array, dt: float) -> tuple[Array, Array]:
        if dt == 0.0:
            return x, P
        return self._unscented_step(x, P, dt)

    def _correct(self, x: Array, P: Array, measurement: Measurement) -> tuple[Array, Array] | float:
        rows, angle, R, threshold = self._measurement[measurement.sensor]
        z = np.array(measurement.values())
        result = selected_update(x, P, z, rows, R, threshold, angle)
        if isinstance(result, float):
            return result
        x_new, P_new, _ = result
        if not -math.pi <= x_new[HEADING] < math.pi:
            x_new[HEADING] = wrap_to_pi(x_new[HEADING])
        return x_new, P_new

    def _forecast(self, horizons: Array) -> PosePrediction:
        step = self.config.forecast_step_s
        n_steps, position = grid_steps(horizons, step)
        t, x, P = self._require_initialised()
        means = np.empty((n_steps + 1, DIMENSION))
        covariances = np.empty((n_steps + 1, 4, 4))
        means[0], covariances[0] = x, P[POSE_BLOCK]
        for k in range(1, n_steps + 1):
            x, P = self._unscented_step(x, P, step)
            means[k], covariances[k] = x, P[POSE_BLOCK]
        low = np.minimum(position.astype(int), n_steps - 1)
        frac = (position - low)[:, None]
        state = means[low] * (1.0 - frac) + means[low + 1] * frac
        covariance = (
            covariances[low] * (1.0 - frac[:, :, None]) + covariances[low + 1] * frac[:, :, None]
        )
        pose = state[:, POSE_ROWS]
        pose[:, 3] = wrap_to_pi(pose[:, 3])
        psi, u, sway = state[:, 2], state[:, 3], state[:, 4]
        velocity = np.column_stack((
            u * np.cos(psi) - sway * np.sin(psi),
            u * np.sin(psi) + sway * np.cos(psi),
            state[:, 12],
            state[:, 5],
        ))  # fmt: skip
        return PosePrediction(t + horizons, pose, velocity, covariance)


def _pose_R(noise) -> Array:
    return np.diag([noise.position_std**2] * 2 + [noise.z_std**2, noise.heading_std**2])


def _cholesky(P: Array) -> Array:
    """Lower Cholesky factor (LAPACK dpotrf); a little diagonal jitter if rounding made P
    indefinite."""
    root, info = dpotrf(P, lower=1, clean=1)
    if info == 0:
        return root
    jitter = 1e-9 * max(float(np.trace(P)) / len(P), 1e-12)
    root, info = dpotrf(0.5 * (P + P.T) + jitter * np.eye(len(P)), lower=1, clean=1)
    if info != 0:
        raise np.linalg.LinAlgError("ukf3d: covariance is not positive definite")
    return root
