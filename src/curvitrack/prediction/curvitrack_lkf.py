"""CurviTrack: the paper's drag-aware linear Kalman filter (section "USV Prediction Model").

State (paper, eq. for b): ``b = [x, y, z, heading, vx, vy, vz, heading_rate]`` in the world frame
(ENU, heading CCW from east). Model (paper): ``b(k+1) = A b(k) + B u(k)`` with the
constant-velocity ``A`` and ``B`` putting ``dt u`` on (vx, vy). The input is the drag acceleration
the hull would feel (paper, drag equations with Kx = 0):

    u = R_wb diag(0, -Ky/m) R_bw [vx, vy]

i.e. the velocity component across the hull decays at the rate ``Ky/m`` [1/s]
(``lateral_drag_per_s``) while the hull turns, so the velocity follows the hull and the
predicted path curves. The input is computed from the estimate and enters the mean only; the
covariance propagates with ``A`` (``P <- A P A^T + Q``), as in a KF with a known input.
Process noise (paper, covariance matrix): diagonal, plus a negative coupling between (vx, vy) and
the heading rate, given as a correlation coefficient (paper: -0.3). Measurement: the deck pose.

Prediction iterates the model at ``prediction_step_s`` (paper: 0.01 s) in closed form: in the body
frame one step multiplies the velocity by the constant matrix ``M = R(-r dt) diag(1, exp(-Ky dt))``,
so the body velocities are a two-number recursion; rotating them to the world frame and summing
them to positions is vectorised (complex numbers x + i y).

The lateral velocity decays over a step by ``exp(-Ky dt)``, the exact solution of the paper's
drag equation over the step; it equals the paper's Euler factor ``1 - Ky dt`` to first order and
stays stable for any step (sensor gaps, large Ky).
"""

from __future__ import annotations

import math

import numpy as np

from curvitrack.geometry import world_to_body_xy, wrap_to_pi
from curvitrack.prediction.base import Array, PosePrediction, grid_steps
from curvitrack.prediction.config import CurviTrackConfig
from curvitrack.prediction.linear import LinearPredictor


class CurviTrack(LinearPredictor):
    """The CurviTrack drag-aware LKF; pose measurements only (AprilTag, or UVDAR)."""

    method = "curvitrack"
    positional = 4
    pose_rows = (0, 1, 2, 3)

    def __init__(self, config: CurviTrackConfig | None = None) -> None:
        super().__init__(config or CurviTrackConfig())
        c = self.config
        # Share of the lateral velocity kept over one prediction step, exp(-Ky dt).
        self._keep = math.exp(-c.lateral_drag_per_s * c.prediction_step_s)

    def _noise_intensity(self) -> Array:
        c = self.config
        std = [
            c.position_noise,
            c.position_noise,
            c.z_noise,
            c.heading_noise,
            c.velocity_noise,
            c.velocity_noise,
            c.vertical_velocity_noise,
            c.heading_rate_noise,
        ]
        Q = np.diag(np.square(std))
        coupling = c.velocity_heading_rate_correlation * c.velocity_noise * c.heading_rate_noise
        Q[[4, 5, 7, 7], [7, 7, 4, 5]] = coupling
        return Q

    def _mean_step(self, x: Array, A: Array, dt: float) -> Array:
        """``A x + B u`` with the drag input u of the paper (Kx = 0)."""
        new = A.dot(x)
        _, _, _, heading, vx, vy, _, _ = x.tolist()
        ny, nx = math.cos(heading), -math.sin(heading)  # body y axis in the world frame
        decay = (1.0 - math.exp(-self.config.lateral_drag_per_s * dt)) * (nx * vx + ny * vy)
        new[4] -= decay * nx
        new[5] -= decay * ny
        return new

    def _forecast(self, horizons: Array) -> PosePrediction:
        x, P = self._x, self._P
        step = self.config.prediction_step_s
        n_steps, position = grid_steps(horizons, step)
        px, py, pz, heading0, vx, vy, vz, rate = x.tolist()
        surge, sway = world_to_body_xy(heading0, vx, vy)
        body = _body_velocities(float(surge), float(sway), rate * step, self._keep, n_steps)
        # World velocity as a complex number: e^(i heading_k) (surge_k + i sway_k).
        world = np.exp(1j * (heading0 + (rate * step) * np.arange(n_steps + 1))) * body
        # Positions are piecewise linear between model steps (p(k+1) = p(k) + dt v(k)).
        low = np.minimum(position.astype(int), n_steps - 1)
        frac = position - low
        at_low = world[low]
        travelled = step * (np.cumsum(world)[low] + (frac - 1.0) * at_low)
        speed = at_low + frac * (world[low + 1] - at_low)
        n = len(horizons)
        pose = np.empty((n, 4))
        pose[:, :2] = (complex(px, py) + travelled).view(np.float64).reshape(n, 2)
        pose[:, 2] = pz + vz * horizons
        pose[:, 3] = wrap_to_pi(heading0 + rate * horizons)
        velocity = np.empty((n, 4))
        velocity[:, :2] = speed.view(np.float64).reshape(n, 2)
        velocity[:, 2] = vz
        velocity[:, 3] = rate
        return PosePrediction(self.t + horizons, pose, velocity, self._pose_covariance(P, position))


def _body_velocities(surge: float, sway: float, turn: float, keep: float, n_steps: int) -> Array:
    """Body-frame velocity [m/s] at steps 0..N: ``v(k+1) = R(-turn) diag(1, keep) v(k)``.

    ``turn`` = heading rate x step [rad], ``keep`` = exp(-Ky dt): the share of the lateral velocity
    that survives one step. Returns ``surge_k + i sway_k``, shape (N + 1,). The recursion runs on
    plain floats (for ~100 steps this beats array operations), stored as (surge, sway) pairs that
    one array conversion turns into complex numbers.
    """
    c, s = math.cos(turn), math.sin(turn)
    a, b, d = c, s * keep, c * keep
    u, w = surge, sway
    pairs = [u, w]
    append = pairs.append
    for _ in range(n_steps):
        u, w = a * u + b * w, d * w - s * u
        append(u)
        append(w)
    return np.array(pairs).view(np.complex128)
