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

Self-calibrating form (``adaptive=True``, the default; docs/prediction.md "Self-calibrating
CurviTrack"): Ky/m is learnt from the accepted poses (:mod:`.drag_calibration`) and chosen by the
scores of past forecasts (:mod:`.drag_selection`); the pose noise is estimated from the same local
fits; the velocity / heading-rate process noise follows manoeuvres (:mod:`.noise_adaptation`); and
the surge is held, as the paper assumes when it sets Kx = 0: in the body frame ``u' = 0`` and
``v' = -(Ky/m)(v - v_ss)`` with ``v_ss = -u (c + r m / Ky)`` (c: the learnt crab angle), solved
exactly over each step, the world velocity turning with the hull. ``adaptive=False`` is the
paper's fixed form described above, unchanged.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from curvitrack.compiled import compiled
from curvitrack.geometry import world_to_body_xy
from curvitrack.prediction.adaptive_config import NoiseAdaptationConfig
from curvitrack.prediction.base import (
    ACCEPTED,
    GATED,
    Array,
    PosePrediction,
    UpdateResult,
    grid_steps,
)
from curvitrack.prediction.config import CurviTrackConfig
from curvitrack.prediction.drag_calibration import DragCalibrationState, LateralDragCalibration
from curvitrack.prediction.drag_selection import DragRateSelector
from curvitrack.prediction.kalman import covariance_time_update
from curvitrack.prediction.linear import LinearPredictor
from curvitrack.prediction.measurements import POSE_SENSORS, Measurement, PoseMeasurement
from curvitrack.prediction.noise_adaptation import ProcessNoiseScale


@dataclass(frozen=True)
class Calibration:
    """What CurviTrack uses now for the hull (``CurviTrack.calibration``).

    Attributes:
        lateral_drag_per_s: Ky/m in use [1/s] (learnt, or the fixed config value).
        relative_std: relative standard deviation of the learnt Ky/m [-] (0 when fixed).
        samples: fit samples the calibration has taken.
        noise_scale: factor on the velocity / heading-rate process noise now [-].
        crab_rad: the hull's learnt sideslip on straight legs [rad] (0 when fixed).
        regression_per_s: the Ky/m that the sideslip regression implies [1/s] (the rate in use
            is chosen by the forecasts' scores around it; equal when fixed).
    """

    lateral_drag_per_s: float
    relative_std: float
    samples: int
    noise_scale: float
    crab_rad: float
    regression_per_s: float


class CurviTrack(LinearPredictor[CurviTrackConfig]):
    """The CurviTrack drag-aware LKF; pose measurements only (AprilTag, or UVDAR).

    With ``config.adaptive`` (the default) Ky/m is learnt online from the accepted poses
    (:mod:`~curvitrack.prediction.drag_calibration`, ``lateral_drag_per_s`` is its prior) and the
    velocity / heading-rate process noise follows manoeuvres
    (:mod:`~curvitrack.prediction.noise_adaptation`). ``adaptive=False`` is the paper's fixed form.
    """

    method = "curvitrack"
    config_class = CurviTrackConfig
    positional = 4
    pose_rows = (0, 1, 2, 3)
    process_noise_fields = (
        "position_noise", "position_noise", "z_noise", "heading_noise", "velocity_noise",
        "velocity_noise", "vertical_velocity_noise", "heading_rate_noise",
    )  # fmt: skip

    def __init__(self, config: CurviTrackConfig | None = None) -> None:
        config = config or CurviTrackConfig()
        self._rate = config.lateral_drag_per_s
        self._crab = 0.0
        self._hold_surge = config.adaptive and config.hold_surge
        self._calibration: LateralDragCalibration | None = None
        self._selector: DragRateSelector | None = None
        self._configured_models: dict = {}
        self._noise = ProcessNoiseScale(
            config.noise_adaptation if config.adaptive else NoiseAdaptationConfig(mode="none")
        )
        if config.adaptive:
            pose_sensor = next(name for name in config.sensors if name in POSE_SENSORS)
            position_std = getattr(config.noise, pose_sensor).position_std
            self._calibration = LateralDragCalibration(
                config.calibration, config.lateral_drag_per_s, position_std
            )
            if config.calibration.selection:
                self._selector = DragRateSelector(config.calibration)
        super().__init__(config)
        self._configured_models = dict(self._models)
        c = self.config
        # The scaled part of the process noise: velocity and heading rate, with their coupling.
        dynamic = [4, 5, 7]
        self._dynamic_noise = np.zeros_like(self._noise_rate)
        self._dynamic_noise[np.ix_(dynamic, dynamic)] = self._noise_rate[np.ix_(dynamic, dynamic)]
        self._max_scale = c.noise_adaptation.max_scale
        self._onset_noise = _integrated_noise(self._dynamic_noise, c.noise_adaptation.onset_s)

    @property
    def calibration(self) -> Calibration:
        """Ky/m and the noise scale in use now."""
        if self._calibration is None:
            return Calibration(self._rate, 0.0, 0, 1.0, 0.0, self._rate)
        state = self._calibration.state
        return Calibration(
            self._rate,
            state.relative_std,
            state.samples,
            self._noise.scale,
            self._crab,
            state.lateral_drag_per_s,
        )

    def reset(self) -> None:
        """Forget everything, the learnt Ky/m included."""
        super().reset()
        if self._calibration is not None:
            self._calibration.reset()
            self._rate = self._calibration.rate
            self._crab = self._calibration.crab
        if self._selector is not None:
            self._selector.reset()
        if self._configured_models:
            self._models = dict(self._configured_models)
        self._noise.reset()

    def _restart_track(self) -> None:
        """A new track of the same hull: the learnt Ky/m is kept, the noise scale starts over."""
        super().reset()
        if self._calibration is not None:
            self._calibration.restart()
        if self._selector is not None:
            self._selector.restart()
        self._noise.reset()

    def _learn(self, measurement: Measurement) -> None:
        calibration = self._calibration
        if calibration is None or type(measurement) is not PoseMeasurement:
            return
        t = measurement.t
        changed = calibration.add(t, measurement.x, measurement.y, measurement.heading)
        if changed:
            self._crab = calibration.crab
            if self.config.calibration.estimate_pose_noise and calibration.noise_known:
                self._set_pose_noise(measurement.sensor, calibration.state)
        selector = self._selector
        if selector is None:
            self._rate = calibration.rate
            return
        changed |= selector.observe(t, measurement.x, measurement.y)
        if selector.due(t):
            selector.issue(t, self._candidate_positions(selector.rates))
        if changed:
            self._rate = selector.choose(calibration.rate)

    def _candidate_positions(self, rates: Array) -> NDArray[np.complex128]:
        """Forecast positions ``x + i y`` [m] ``selection_horizon_s`` ahead, one per rate."""
        step = self.config.prediction_step_s
        n = max(1, round(self.config.calibration.selection_horizon_s / step))
        px, py, _, heading, vx, vy, _, rate = self._require_initialised()[1].tolist()
        surge, sway = (float(v) for v in world_to_body_xy(heading, vx, vy))
        steps = np.arange(n)
        phase = np.exp(1j * (heading + rate * step * steps))
        keep = np.exp(-np.outer(rates, step * steps))
        if self._hold_surge:
            steady = (-surge * (self._crab + rate / rates))[:, None]
            body = surge + 1j * (steady + (sway - steady) * keep)
        else:
            kept = np.exp(-rates * step)
            body = np.array([_body_velocities(surge, sway, rate * step, k, n)[:n] for k in kept])
        return complex(px, py) + step * (body * phase).sum(axis=1)

    def _set_pose_noise(self, sensor: str, state: DragCalibrationState) -> None:
        """The sensor's measurement noise R from the calibration's estimate (x, y, heading)."""
        rows, angle, R, threshold = self._models[sensor]
        R = R.copy()
        R[0, 0] = R[1, 1] = state.position_std**2
        R[3, 3] = state.heading_std**2
        floor = self.config.calibration.noise_floor_fraction**2 * self._configured_models[sensor][2]
        self._models[sensor] = (rows, angle, np.maximum(R, floor), threshold)

    def _noise_intensity(self) -> Array:
        """The diagonal intensity with the velocity / heading-rate correlation."""
        c = self.config
        Q = super()._noise_intensity()
        coupling = c.velocity_heading_rate_correlation * c.velocity_noise * c.heading_rate_noise
        Q[[4, 5, 7, 7], [7, 7, 4, 5]] = coupling
        return Q

    def _propagate(self, x: Array, P: Array, dt: float) -> tuple[Array, Array]:
        """Time update with the velocity / heading-rate noise times the current noise scale."""
        if dt == 0.0:
            return x, P
        A, Q = self._transition(dt)
        scale = self._noise.scale
        if scale != 1.0:
            Q = Q + ((scale - 1.0) * dt) * self._dynamic_noise
        return self._mean_step(x, A, dt), covariance_time_update(P, A, Q)

    def _step(self, measurement: Measurement) -> UpdateResult:
        """Propagate and correct; a gated pose is retried with the largest noise scale."""
        noise = self._noise
        t, x, P = self._require_initialised()
        dt = measurement.t - t
        x, P = self._propagate(x, P, dt)
        result = self._correct_with_distance(x, P, measurement)
        if isinstance(result, float) and noise.retries:
            P = P + self._max_scale * self._onset_noise
            result = self._correct_with_distance(x, P, measurement)
            if not isinstance(result, float):
                noise.manoeuvre()
        if isinstance(result, float):
            return GATED
        self._x, self._P, d2 = result
        noise.observe(d2, len(measurement.values()), dt)
        self.t = measurement.t
        return ACCEPTED

    def _mean_step(self, x: Array, A: Array, dt: float) -> Array:
        """``A x + B u`` with the drag input u: the paper's (Kx = 0), or with the surge held."""
        new = A.dot(x)
        _, _, _, heading, vx, vy, _, rate = x.tolist()
        ny, nx = math.cos(heading), -math.sin(heading)  # body y axis in the world frame
        keep = math.exp(-self._rate * dt)
        if self._hold_surge:
            surge, sway = ny * vx - nx * vy, nx * vx + ny * vy
            steady = -surge * (self._crab + rate / self._rate)
            sway = steady + (sway - steady) * keep
            turned = heading + rate * dt
            c, s = math.cos(turned), math.sin(turned)
            new[4] = c * surge - s * sway
            new[5] = s * surge + c * sway
            return new
        decay = (1.0 - keep) * (nx * vx + ny * vy)
        new[4] -= decay * nx
        new[5] -= decay * ny
        return new

    def _forecast(self, horizons: Array) -> PosePrediction:
        t, x, P = self._require_initialised()
        step = self.config.prediction_step_s
        n_steps, position = grid_steps(horizons, step)
        px, py, pz, heading0, vx, vy, vz, rate = x.tolist()
        cos, sin = math.cos(heading0), math.sin(heading0)
        surge, sway = cos * vx + sin * vy, cos * vy - sin * vx  # world_to_body_xy on floats
        keep = math.exp(-self._rate * step)
        if self._hold_surge:
            steady = -surge * (self._crab + rate / self._rate)
            body = _held_surge_body(surge, sway, steady, keep, n_steps)
        else:
            body = _body_velocities(surge, sway, rate * step, keep, n_steps)
        n = len(horizons)
        pose, velocity = np.empty((n, 4)), np.empty((n, 4))
        _fill_forecast(
            (px, py, pz, heading0), vz, rate, body, step, horizons, position, pose, velocity
        )
        return PosePrediction(t + horizons, pose, velocity, self._pose_covariance(P, position))


def _integrated_noise(intensity: Array, duration: float) -> Array:
    """Process noise that ``intensity`` (on the rates only) builds over ``duration`` [s] in the
    constant-velocity model: rates ``N T``, rate-position ``N T^2 / 2``, positions ``N T^3 / 3``."""
    n = len(intensity) // 2
    rates = intensity[n:, n:]
    Q = np.zeros_like(intensity)
    Q[:n, :n] = rates * duration**3 / 3.0
    Q[:n, n:] = Q[n:, :n] = rates * duration**2 / 2.0
    Q[n:, n:] = rates * duration
    return Q


@compiled
def _body_velocities(
    surge: float, sway: float, turn: float, keep: float, n_steps: int
) -> NDArray[np.complex128]:
    """Body-frame velocity [m/s] at steps 0..N: ``v(k+1) = R(-turn) diag(1, keep) v(k)``.

    ``turn`` = heading rate x step [rad], ``keep`` = exp(-Ky dt): the share of the lateral velocity
    that survives one step. Returns ``surge_k + i sway_k``, shape (N + 1,).
    """
    c, s = math.cos(turn), math.sin(turn)
    a, b, d = c, s * keep, c * keep
    u, w = surge, sway
    body = np.empty(n_steps + 1, dtype=np.complex128)
    body[0] = complex(u, w)
    for k in range(1, n_steps + 1):
        u, w = a * u + b * w, d * w - s * u
        body[k] = complex(u, w)
    return body


@compiled
def _held_surge_body(
    surge: float, sway: float, steady: float, keep: float, n_steps: int
) -> NDArray[np.complex128]:
    """Body-frame velocity [m/s] at steps 0..N with the surge held: the sway relaxes to its
    ``steady`` value, ``keep`` (= exp(-Ky dt)) of the difference surviving each step. Returns
    ``surge + i sway_k``, shape (N + 1,)."""
    body = np.empty(n_steps + 1, dtype=np.complex128)
    for k in range(n_steps + 1):
        body[k] = complex(surge, steady + (sway - steady) * keep**k)
    return body


@compiled
def _fill_forecast(
    start: tuple[float, float, float, float], vz: float, rate: float,
    body: NDArray[np.complex128], step: float, horizons: Array, position: Array, pose: Array,
    velocity: Array,
) -> None:  # fmt: skip
    """The forecast's rows (N, 4) into ``pose`` (x, y, z [m], heading [rad] in [-pi, pi)) and
    ``velocity`` (their rates) at ``horizons`` [s], i.e. at ``position`` (fractional model
    steps of ``step`` [s]), from the pose now ``start`` (x, y, z, heading), the vertical speed
    [m/s], the heading rate [rad/s] and the body velocities ``body`` at steps 0..K
    (``surge_k + i sway_k``).

    The world velocity is ``e^(i (heading + k rate step)) body_k``; positions are piecewise
    linear between model steps (p(k+1) = p(k) + dt v(k)), velocities linear between steps;
    z and the heading change at constant rates.
    """
    x, y, z, heading = start
    turn = rate * step
    n_steps = len(body) - 1
    world = np.empty(n_steps + 1, dtype=np.complex128)
    travelled = np.empty(n_steps + 1, dtype=np.complex128)  # sum of world[0..k]
    total = 0j
    for k in range(n_steps + 1):
        world[k] = cmath.exp(1j * (heading + turn * k)) * body[k]
        total += world[k]
        travelled[k] = total
    for j in range(len(position)):
        low = min(int(position[j]), n_steps - 1)
        frac = position[j] - low
        at_low = world[low]
        moved = step * (travelled[low] + (frac - 1.0) * at_low)
        speed = at_low + frac * (world[low + 1] - at_low)
        pose[j, 0], pose[j, 1] = x + moved.real, y + moved.imag
        pose[j, 2] = z + vz * horizons[j]
        pose[j, 3] = (heading + rate * horizons[j] + math.pi) % (2.0 * math.pi) - math.pi
        velocity[j, 0], velocity[j, 1] = speed.real, speed.imag
        velocity[j, 2], velocity[j, 3] = vz, rate
