"""Deck heave predictor after Gupta et al. 2022 (RA-L 8(2)), as CurviTrack uses it for z.

A sliding window of deck z [m] (``window_s``) is resampled onto a uniform grid and
Fourier-analysed (Hann window); the strongest spectral peaks between ``min_frequency_hz`` and
``max_frequency_hz`` whose amplitude reaches ``amplitude_threshold_m`` are the wave modes (at
most ``max_modes``, frequencies refined by parabolic interpolation of the log spectrum). The deck
motion is then the linear model

    z(t) = c + sum_i a_i cos(w_i (t - t0)) + b_i sin(w_i (t - t0))

whose coefficients (offset, amplitude and phase of each mode) are fitted by least squares over
the window and refined by a linear KF at every new sample (random-walk coefficients, the project's
one gated Kalman update). The modes are re-identified every ``refit_interval_s``, once the window
spans one period of ``min_frequency_hz`` to within half a step of the resampling grid (the
window keeps the samples of the last ``window_s``, so with the default 20 s = 1 / 0.05 Hz its span
is just below 20 s unless a sample falls on the boundary). Prediction: z
and its rate dz/dt [m/s] at future times with the standard deviation of z.

**Nowcast** (our addition, docs/prediction.md "Heave"): a few modes do not hold a broadband sea,
and the mode model's rate is poor even now. The residual of the last ``nowcast_window_s`` of
samples against the current mode model is fitted by a polynomial of ``nowcast_order`` in time
(least squares); its level r0 and rate r1 at the latest sample, each shrunk by its
signal-to-noise r^2 / (r^2 + var) (var from ``measurement_std``), continue as a line faded out as
exp(-tau / T), T = ``nowcast_decay_s``:

    z(tau) = modes(tau) + (r0 + r1 tau) exp(-tau / T),   vz(tau) = d/dtau of the same

so that short horizons follow the recent samples and long ones the modes.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.checks import first_non_finite
from curvitrack.compiled import compiled
from curvitrack.errors import InputError
from curvitrack.prediction.base import NON_FINITE, NOT_INCREASING, OUTLIER, UpdateResult
from curvitrack.prediction.config import HeaveConfig
from curvitrack.prediction.kalman import gate_threshold, gated_update

Array = NDArray[np.float64]


@dataclass(frozen=True)
class HeavePrediction:
    """Predicted deck heave: times [s], z [m], vertical velocity [m/s], std of z [m] (all (N,))."""

    t: Array
    z: Array
    vz: Array
    z_std: Array


class HeavePredictor:
    """FFT mode identification plus KF refinement of deck z (see module docstring)."""

    def __init__(self, config: HeaveConfig | None = None, gate_probability: float = 0.9999) -> None:
        self.config = config or HeaveConfig()
        self._threshold = gate_threshold(gate_probability, 1)
        self.rejections: Counter[str] = Counter()
        # The window's sample times [s] and heights [m], as floats (cheap to turn into arrays).
        self._times: deque[float] = deque()
        self._heights: deque[float] = deque()
        self.frequencies = np.empty(0)  # identified mode frequencies [rad/s]
        #: the mode model's coefficients and their covariance, once the modes are identified
        self._fit: tuple[Array, Array] | None = None
        self._t0 = 0.0
        self._last_fit = -math.inf
        self.t: float | None = None
        # The nowcast's sample times [s] and heights [m].
        self._recent_times: deque[float] = deque()
        self._recent_heights: deque[float] = deque()
        # What predict derives from the samples alone, computed once per sample: the held
        # (mean, std) while no modes are identified, the nowcast's (level, rate) or None.
        self._held: tuple[float, float] | None = None
        self._line: tuple[float, float] | None = None
        self._line_fitted = False  # whether _line holds this sample's fit

    def update(self, t: float, z: float) -> UpdateResult:
        """Take one deck height sample z [m] at time t [s] (strictly increasing)."""
        if not (math.isfinite(t) and math.isfinite(z)):
            return self._reject(NON_FINITE)
        last = self.t
        if last is not None and t <= last:
            return self._reject(NOT_INCREASING)
        self._held, self._line_fitted = None, False
        c = self.config
        if last is not None and t - last > c.reinit_gap_s:
            self._times.clear()
            self._heights.clear()
            self._recent_times.clear()
            self._recent_heights.clear()
            self._fit = None
            self.frequencies = np.empty(0)
            self._last_fit = -math.inf
        if self._fit is not None and last is not None:  # a fit exists only after samples
            theta, P = self._fit
            P, y, S, C = _innovation(
                theta, P, c.amplitude_noise**2 * (t - last), t - self._t0, self.frequencies, z,
                c.measurement_std**2,
            )  # fmt: skip
            result = gated_update(theta, P, y, S, C, self._threshold)
            if isinstance(result, float):
                # A rejected sample changes nothing: the fit stays at self.t, so the next
                # sample grows its covariance once over the whole interval (keeping this growth
                # too counted the interval up to the outlier twice). A run of outliers longer
                # than reinit_gap_s restarts the predictor (the gap is counted from self.t).
                return self._reject(OUTLIER)
            self._fit = result[0], result[1]
        self.t = t
        times = self._times
        _slide(times, self._heights, t, z, c.window_s)
        _slide(self._recent_times, self._recent_heights, t, z, c.nowcast_window_s)
        span = t - times[0]
        needed = 1.0 / c.min_frequency_hz - 0.5 / c.resample_rate_hz
        if t - self._last_fit >= c.refit_interval_s and span >= needed:
            self._identify()
            self._last_fit = t
        return UpdateResult(True)

    def _window(self) -> tuple[Array, Array]:
        """The window's sample times [s] and heights [m] as (n,) arrays."""
        n = len(self._times)
        return np.fromiter(self._times, float, n), np.fromiter(self._heights, float, n)

    def _reject(self, reason: str) -> UpdateResult:
        self.rejections[reason] += 1
        return UpdateResult(False, reason)

    def _identify(self) -> None:
        """FFT of the resampled window -> mode frequencies; least-squares coefficients."""
        c = self.config
        times, values = self._window()
        grid = np.arange(times[0], times[-1], 1.0 / c.resample_rate_hz)
        samples = np.interp(grid, times, values)
        samples = samples - samples.mean()
        taper = np.hanning(len(samples))
        spectrum = np.abs(np.fft.rfft(samples * taper))
        amplitude = 2.0 * spectrum / taper.sum()
        freqs = np.fft.rfftfreq(len(samples), 1.0 / c.resample_rate_hz)
        peaks = [
            k for k in range(1, len(spectrum) - 1)
            if spectrum[k] >= spectrum[k - 1] and spectrum[k] > spectrum[k + 1]
            and c.min_frequency_hz <= freqs[k] <= c.max_frequency_hz
            and amplitude[k] >= c.amplitude_threshold_m
        ]  # fmt: skip
        peaks = sorted(peaks, key=lambda k: -spectrum[k])[: c.max_modes]
        step = freqs[1] - freqs[0] if len(freqs) > 1 else 0.0
        refined = []
        for k in peaks:
            a, b, d = np.log(spectrum[k - 1 : k + 2] + 1e-300)
            offset = 0.5 * (a - d) / (a - 2 * b + d) if a - 2 * b + d != 0 else 0.0
            refined.append(2 * math.pi * (freqs[k] + offset * step))
        self.frequencies = np.array(sorted(refined))
        self._t0 = times[-1]
        H = _regressors(times - self._t0, self.frequencies)
        theta, *_ = np.linalg.lstsq(H, values, rcond=None)
        P = c.measurement_std**2 * np.linalg.pinv(H.T @ H)
        # float64 in, float64 out (numpy's stubs say only "floating"): no conversion happens
        self._fit = np.asarray(theta, dtype=np.float64), np.asarray(P, dtype=np.float64)

    def predict(self, horizons: ArrayLike) -> HeavePrediction:
        """Deck z, dz/dt and std of z ``horizons`` (>= 0) seconds after the latest sample."""
        if self.t is None:
            raise InputError("the heave predictor has no samples yet")
        h = np.atleast_1d(np.asarray(horizons, dtype=float))
        if first_non_finite(h) >= 0 or (h < 0).any():
            raise InputError(f"horizons must be finite and >= 0 s, got {h.tolist()}")
        now = self.t
        t = now + h
        if self._fit is None:  # not enough data for the modes yet: hold the mean
            if self._held is None:
                _, values = self._window()
                mean, std = _mean_std(values)
                self._held = (mean, std if len(values) > 1 else self.config.measurement_std)
            mean, std = self._held
            n = len(h)
            return HeavePrediction(t, np.full(n, mean), np.zeros(n), np.full(n, std))
        theta, P = self._fit
        if not self._line_fitted:
            self._line, self._line_fitted = self._nowcast_line(theta, now), True
        level, rate = (0.0, 0.0) if self._line is None else self._line
        z, vz, z_std = _forecast(
            h, now - self._t0, self.frequencies, theta, P, level, rate,
            self.config.nowcast_decay_s,
        )  # fmt: skip
        return HeavePrediction(t, z, vz, z_std)

    def _nowcast_line(self, theta: Array, now: float) -> tuple[float, float] | None:
        """The nowcast's level [m] and rate [m/s] at the latest sample ``now`` [s] against the
        mode model ``theta``; None when off or when the nowcast window holds too few samples
        to fit it."""
        c = self.config
        order = c.nowcast_order
        n = len(self._recent_times)
        if c.nowcast_window_s <= 0.0 or n < order + 2:
            return None
        times = np.fromiter(self._recent_times, float, n)
        values = np.fromiter(self._recent_heights, float, n)
        level, rate = _nowcast_fit(
            times, values, self.frequencies, theta, self._t0, now, order, c.measurement_std
        )
        return level, rate


def _slide(times: deque[float], heights: deque[float], t: float, z: float, span: float) -> None:
    """Append the sample (t, z) to a window and drop the samples older than ``span`` [s]."""
    times.append(t)
    heights.append(z)
    while times[0] < t - span:
        times.popleft()
        heights.popleft()


@compiled
def _innovation(
    theta: Array, P: Array, growth: float, tau: float, frequencies: Array, z: float,
    measurement_variance: float,
) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """The mode model's Kalman inputs for a sample ``z`` [m] at ``tau`` = t - t0 [s]: the
    coefficients' covariance after the random walk (``P`` + ``growth`` I, growth = noise^2 dt),
    the innovation y (1,), its variance S (1, 1) = h^T P h + R and the cross covariance C = P h
    (k, 1), for :func:`~curvitrack.prediction.kalman.gated_update`."""
    k = len(theta)
    grown = P.copy()
    for a in range(k):
        grown[a, a] += growth
    h = np.empty(k)
    predicted = _mode_sum(tau, frequencies, theta, h)[0]
    C = np.empty((k, 1))
    variance = measurement_variance
    for a in range(k):
        total = 0.0
        for b in range(k):
            total += grown[a, b] * h[b]
        C[a, 0] = total
        variance += h[a] * total
    y = np.full(1, z - predicted)
    return grown, y, np.full((1, 1), variance), C


@compiled
def _fill_row(tau: float, frequencies: Array, row: Array) -> None:
    """The regressors [1, cos(w_i tau), sin(w_i tau), ...] at ``tau`` = t - t0 [s] into ``row``
    (1 + 2 m,)."""
    row[0] = 1.0
    for i in range(len(frequencies)):
        row[1 + 2 * i] = math.cos(tau * frequencies[i])
        row[2 + 2 * i] = math.sin(tau * frequencies[i])


@compiled
def _regressors(tau: Array, frequencies: Array) -> Array:
    """The regressor rows at ``tau`` = t - t0 [s] (N,), shape (N, 1 + 2 m)."""
    H = np.empty((len(tau), 1 + 2 * len(frequencies)))
    for j in range(len(tau)):
        _fill_row(tau[j], frequencies, H[j])
    return H


@compiled
def _mode_sum(tau: float, frequencies: Array, theta: Array, row: Array) -> tuple[float, float]:
    """The mode model's z [m] and dz/dt [m/s] at ``tau`` = t - t0 [s]; ``row`` (1 + 2 m,) takes
    the regressors (:func:`_fill_row`)."""
    _fill_row(tau, frequencies, row)
    z, vz = theta[0], 0.0
    for i in range(len(frequencies)):
        w, c, s = frequencies[i], row[1 + 2 * i], row[2 + 2 * i]
        z += theta[1 + 2 * i] * c + theta[2 + 2 * i] * s
        vz += w * (theta[2 + 2 * i] * c - theta[1 + 2 * i] * s)
    return z, vz


@compiled
def _forecast(
    h: Array, since_t0: float, frequencies: Array, theta: Array, P: Array, level: float,
    rate: float, decay: float,
) -> tuple[Array, Array, Array]:  # fmt: skip
    """z [m], dz/dt [m/s] and the std of z [m] ``h`` [s] (N,) after the latest sample, which is
    ``since_t0`` [s] after the modes' t0: the mode model (coefficients ``theta``, covariance
    ``P``: std = sqrt(h^T P h)) plus the nowcast's line ``level + rate h`` faded by
    exp(-h / ``decay``) (module docstring; level = rate = 0 without a nowcast)."""
    n, k = len(h), len(theta)
    z, vz, z_std = np.empty(n), np.empty(n), np.empty(n)
    row = np.empty(k)
    for j in range(n):
        z[j], vz[j] = _mode_sum(since_t0 + h[j], frequencies, theta, row)
        total = 0.0
        for a in range(k):
            inner = 0.0
            for b in range(k):
                inner += P[a, b] * row[b]
            total += row[a] * inner
        z_std[j] = math.sqrt(max(total, 0.0))
        fade = math.exp(-h[j] / decay)
        line = level + rate * h[j]
        z[j] += line * fade
        vz[j] += (rate - line / decay) * fade
    return z, vz, z_std


@compiled
def _nowcast_fit(
    times: Array, values: Array, frequencies: Array, theta: Array, t0: float, now: float,
    order: int, measurement_std: float,
) -> tuple[float, float]:  # fmt: skip
    """Level [m] and rate [m/s] at ``now`` [s] of the polynomial of degree ``order`` fitted by
    least squares (normal equations, pseudo-inverse) to the residual of the samples (``times``,
    ``values``) against the mode model, each shrunk by its signal-to-noise r^2 / (r^2 + var)
    (module docstring, "Nowcast")."""
    n, k = len(times), order + 1
    V = np.empty((n, k))
    residual = np.empty(n)
    row = np.empty(len(theta))
    for j in range(n):
        residual[j] = values[j] - _mode_sum(times[j] - t0, frequencies, theta, row)[0]
        V[j, 0] = 1.0
        for p in range(1, k):
            V[j, p] = V[j, p - 1] * (times[j] - now)
    inverse = np.linalg.pinv(V.T @ V)  # (order + 1)^2: the normal equations' inverse
    coefficients = inverse @ (V.T @ residual)
    shrunk = np.zeros(2)
    for p in range(min(k, 2)):
        variance = measurement_std**2 * inverse[p, p]
        shrunk[p] = coefficients[p] ** 3 / (coefficients[p] ** 2 + variance)
    return shrunk[0], shrunk[1]


@compiled
def _mean_std(values: Array) -> tuple[float, float]:
    """Mean and (population) standard deviation of ``values`` (n >= 1,)."""
    return values.mean(), values.std()
