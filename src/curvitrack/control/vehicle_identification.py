"""Identify a vehicle's velocity response (time constant and delay) from a log of commanded and
achieved velocity: what ``curvitrack identify-vehicle`` fits (docs/vehicle-identification.md).

Model, per world axis (x, y, z) independently: a first-order lag behind a pure delay,

    dv/dt = (c(t - d) - v) / tau,

with c the velocity command [m/s], held between its samples (zero-order hold), v the achieved
velocity [m/s], tau >= 0 the response time [s] and d >= 0 the delay [s]. On a uniform grid of step
h, with d = (m + f) h (m whole, 0 <= f < 1) and a = exp(-h / tau), the delayed command over
[t_k, t_k+1) is c_(k-m-1) for the first f h and c_(k-m) for the rest, so the exact discretisation
is

    v_(k+1) = a v_k + (a^(1-f) - a) c_(k-m-1) + (1 - a^(1-f)) c_(k-m),

started at the first measured velocity, with the first command held before the log.

Fit (output error): minimise the sum of squared differences between this simulation and the
measured velocity over 0 <= tau <= ``max_response_time`` and 0 <= d <= ``max_delay``: for each d of
a grid (steps of the log's sample time, or coarser for a very fast log), a bounded scalar
minimisation over tau; then a bounded scalar minimisation over d between the best grid point's
neighbours, with tau minimised at each d. Reported per axis: tau, d, the RMS residual [m/s] and
R^2 = 1 - SSE / sum((v - mean v)^2), the fraction of the velocity's variance the model explains;
an axis whose command never changes by ``min_command_change``, whose fit explains less than
``min_r_squared`` or lies at a search bound gets a message instead of numbers.

No dependency on curvitrack.sim: it runs on logs of real vehicles.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar
from scipy.signal import lfilter

from curvitrack.control.vehicle_identification_config import IdentificationConfig
from curvitrack.errors import InputError

AXIS_NAMES = ("x", "y", "z")
AxisStatus = Literal["ok", "no-excitation", "poor-fit", "at-bound"]


@dataclass(frozen=True)
class AxisFit:
    """The fit of one axis; the numbers are None where the status says why there are none.

    Attributes:
        axis: "x", "y" or "z" (world frame).
        status: "ok", "no-excitation", "poor-fit" or "at-bound".
        message: why the axis is not usable ("" when it is).
        response_time: tau [s] (None unless ok).
        delay: d [s] (None unless ok).
        rms: RMS residual of the simulated to the measured velocity [m/s] (None: not fitted).
        r_squared: fraction of the measured velocity's variance explained (None: not fitted,
            or the velocity is constant).
        equivalent_lag: tau [s] of the best delay-free lag, d = 0 (None unless ok): the
            alternative model of a response that is not a lag behind a delay.
    """

    axis: str
    status: AxisStatus
    message: str
    response_time: float | None
    delay: float | None
    rms: float | None
    r_squared: float | None
    equivalent_lag: float | None = None

    @property
    def usable(self) -> bool:
        return self.status == "ok"


@dataclass(frozen=True)
class VehicleIdentification:
    """The fit of a log: per axis, and the values for :class:`~curvitrack.control.
    mission_config.VehicleLimits` (None where no axis gives one).

    Attributes:
        axes: the three axis fits, x, y, z.
        samples: samples fitted.
        sample_time: step of the fitted grid [s].
        resampled: the log's steps were not uniform and it was resampled on the grid.
        horizontal_response_time: the mean of the usable x and y response times [s].
        vertical_response_time: the z response time [s].
        command_delay: the largest delay of the usable horizontal axes, x and y (the z delay
            when neither is usable) [s].
        vertical_command_delay: the z delay [s] (a multicopter's thrust answers before its
            tilt: the vertical delay is the shorter).
        equivalent_horizontal_response_time, equivalent_vertical_response_time: the same as
            the response times for the delay-free lags (:attr:`AxisFit.equivalent_lag`).
        warnings: what the user should know about these values.
    """

    axes: tuple[AxisFit, ...]
    samples: int
    sample_time: float
    resampled: bool
    horizontal_response_time: float | None
    vertical_response_time: float | None
    command_delay: float | None
    vertical_command_delay: float | None
    equivalent_horizontal_response_time: float | None
    equivalent_vertical_response_time: float | None
    warnings: tuple[str, ...]

    def as_dict(self) -> dict:
        """A JSON-ready dict."""
        result = asdict(self)
        result["axes"] = {fit.axis: asdict(fit) for fit in self.axes}
        result["warnings"] = list(self.warnings)
        return result


def simulate_response(
    command: ArrayLike, v0: float, sample_time: float, response_time: float, delay: float
) -> NDArray[np.float64]:
    """The model's velocity [m/s] on a uniform grid of step ``sample_time`` [s]: the command
    [m/s] held between samples (the first held before them), delayed by ``delay`` [s], through
    the lag ``response_time`` [s], from ``v0`` [m/s] (module docstring's discretisation)."""
    c = np.asarray(command, dtype=float)
    steps = delay / sample_time
    whole = math.floor(steps)
    fraction = steps - whole
    a = math.exp(-sample_time / response_time) if response_time > 0.0 else 0.0
    partial = a ** (1.0 - fraction)
    padded = np.concatenate([np.full(whole + 1, c[0]), c])  # padded[i] = c_(i - whole - 1)
    n = len(c)
    drive = (1.0 - partial) * padded[1:n] + (partial - a) * padded[: n - 1]
    out = np.empty(n)
    out[0] = v0
    out[1:] = lfilter([1.0], [1.0, -a], drive, zi=[a * v0])[0]
    return out


Series = NDArray[np.float64]


def _sse(
    command: Series, velocity: Series, sample_time: float, response_time: float, delay: float
) -> float:
    error = simulate_response(command, velocity[0], sample_time, response_time, delay) - velocity
    return float(np.sum(error**2))


def _best_response_time(
    command: Series,
    velocity: Series,
    sample_time: float,
    delay: float,
    config: IdentificationConfig,
) -> tuple[float, float]:
    """(tau [s], SSE) minimising the error at this delay."""
    result = minimize_scalar(
        lambda tau: _sse(command, velocity, sample_time, tau, delay),
        bounds=(0.0, config.max_response_time),
        method="bounded",
        options={"xatol": config.response_time_tolerance},
    )
    return float(result.x), float(result.fun)


def equivalent_lag(
    command: Series, velocity: Series, sample_time: float, config: IdentificationConfig
) -> float:
    """tau [s] of the delay-free first-order lag whose response to ``command`` (zero-order
    hold on a uniform grid of step ``sample_time`` [s]) fits ``velocity`` best in least squares:
    the equivalent lag of a response that is not a lag behind a delay."""
    return _best_response_time(command, velocity, sample_time, 0.0, config)[0]


def fit_axis(
    command: Series,
    velocity: Series,
    sample_time: float,
    config: IdentificationConfig,
    axis: str = "x",
) -> AxisFit:
    """Fit tau and d of one axis: its command and measured velocity [m/s] on a uniform grid of
    step ``sample_time`` [s] (module docstring)."""
    swing = float(np.ptp(command))
    if swing < config.min_command_change:
        message = (
            f"no excitation: the {axis} command never changes by more than "
            f"{config.min_command_change:g} m/s (it spans {swing:.3f} m/s); fly steps on this "
            "axis to identify it"
        )
        return _unusable(axis, "no-excitation", message, rms=None, r_squared=None)
    step = max(sample_time, config.max_delay / (config.max_delay_grid_points - 1))
    grid = np.arange(0.0, config.max_delay + 0.5 * step, step)
    grid = grid[grid <= config.max_delay]
    scores = [_best_response_time(command, velocity, sample_time, d, config)[1] for d in grid]
    best = int(np.argmin(scores))
    low, high = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    delay = float(grid[best])
    if high > low:
        refined = minimize_scalar(
            lambda d: _best_response_time(command, velocity, sample_time, d, config)[1],
            bounds=(low, high),
            method="bounded",
            options={"xatol": config.delay_tolerance},
        )
        if refined.fun < scores[best]:
            delay = float(refined.x)
    tau, sse = _best_response_time(command, velocity, sample_time, delay, config)
    fit = _judge(axis, tau, delay, sse, velocity, config)
    if not fit.usable:
        return fit
    equivalent = equivalent_lag(command, velocity, sample_time, config)
    return dataclasses.replace(fit, equivalent_lag=equivalent)


def _judge(
    axis: str, tau: float, delay: float, sse: float, velocity: Series, config: IdentificationConfig
) -> AxisFit:
    """The fit's status from its R^2 and where tau and d lie in their ranges."""
    rms = math.sqrt(sse / len(velocity))
    total = float(np.sum((velocity - velocity.mean()) ** 2))
    if total == 0.0:
        message = (
            f"poor fit: the measured {axis} velocity is constant, the vehicle did not respond "
            "to the command"
        )
        return _unusable(axis, "poor-fit", message, rms=rms, r_squared=None)
    r2 = 1.0 - sse / total
    if r2 < config.min_r_squared:
        message = (
            f"poor fit: the model explains R^2 = {r2:.3f} of the {axis} velocity's variance "
            f"(< min_r_squared {config.min_r_squared:g}; RMS {rms:.3f} m/s): not a first-order "
            "lag with delay, or the log is not a step test"
        )
        return _unusable(axis, "poor-fit", message, rms=rms, r_squared=r2)
    bounds = []
    if tau >= config.max_response_time - config.bound_margin:
        bounds.append(f"tau at max_response_time {config.max_response_time:g} s")
    if config.max_delay > 0.0 and config.max_delay - delay <= config.bound_margin:  # 0: no d
        bounds.append(f"d at max_delay {config.max_delay:g} s")
    if bounds:
        message = f"at the search bound: {' and '.join(bounds)}; raise the bound and fit again"
        return _unusable(axis, "at-bound", message, rms=rms, r_squared=r2)
    return AxisFit(axis, "ok", "", response_time=tau, delay=delay, rms=rms, r_squared=r2)


def _unusable(
    axis: str, status: AxisStatus, message: str, *, rms: float | None, r_squared: float | None
) -> AxisFit:
    return AxisFit(axis, status, message, None, None, rms=rms, r_squared=r_squared)


def uniform_grid(
    t: Series, command: Series, velocity: Series, config: IdentificationConfig
) -> tuple[float, Series, Series, bool]:
    """(step [s], command, velocity, resampled) on a uniform grid: the log's own samples when
    its steps are uniform within ``uniform_step_tolerance``, else a grid of the median step h
    with the velocity interpolated linearly and each command from the grid point nearest to its
    sample on.

    Nearest, not the next grid point (a strict hold): the model applies a grid point's command
    from that point on, so a change moves by at most h / 2 either way, on average not at all; a
    strict hold would move every change later by h / 2 on average and shorten the fitted delay by
    that much."""
    steps = np.diff(t)
    median = float(np.median(steps))
    if np.all(np.abs(steps - median) <= config.uniform_step_tolerance * median):
        return float((t[-1] - t[0]) / (len(t) - 1)), command, velocity, False
    grid = t[0] + median * np.arange(int((t[-1] - t[0]) / median) + 1)
    held = np.searchsorted(t, grid + 0.5 * median, side="right") - 1
    resampled = np.column_stack([np.interp(grid, t, column) for column in velocity.T])
    return median, command[held], resampled, True


def _check_log(t: Series, command: Series, velocity: Series, config: IdentificationConfig) -> None:
    n = len(t)
    if t.ndim != 1 or command.shape != (n, 3) or velocity.shape != (n, 3):
        raise InputError(
            f"t, command and velocity must have shapes (N,), (N, 3), (N, 3); got {t.shape}, "
            f"{command.shape}, {velocity.shape}"
        )
    for name, values in (("t", t), ("command", command), ("velocity", velocity)):
        finite = np.isfinite(values).reshape(n, -1).all(axis=1)
        if not finite.all():
            row = int(np.flatnonzero(~finite)[0])
            raise InputError(f"{name} is not finite at row {row}")
    if n < config.min_samples:
        raise InputError(f"the log has {n} samples; the fit needs at least {config.min_samples}")
    if not np.all(np.diff(t) > 0.0):
        row = int(np.flatnonzero(np.diff(t) <= 0.0)[0]) + 1
        raise InputError(f"t is not strictly increasing at row {row} (t = {t[row]})")


def identify_vehicle(
    t: ArrayLike,
    command: ArrayLike,
    velocity: ArrayLike,
    config: IdentificationConfig | None = None,
) -> VehicleIdentification:
    """Fit each axis of a log and combine them into VehicleLimits' values.

    Args:
        t: (N,) sample times [s], strictly increasing.
        command: (N, 3) world velocity command in force at each time [m/s].
        velocity: (N, 3) measured world velocity [m/s].
        config: search ranges and thresholds (default: :class:`IdentificationConfig`).

    The horizontal response time is the mean of the usable x and y fits (a warning when they
    differ by more than ``max_horizontal_mismatch``); the delay is the largest of the usable axes
    (VehicleLimits has one delay for all axes; docs/vehicle-identification.md says why the
    largest).

    Raises:
        InputError: wrong shapes, non-finite values, unsorted or repeated times, too few samples.
    """
    config = IdentificationConfig() if config is None else config
    t = np.asarray(t, dtype=float)
    command, velocity = np.asarray(command, dtype=float), np.asarray(velocity, dtype=float)
    _check_log(t, command, velocity, config)
    h, c, v, resampled = uniform_grid(t, command, velocity, config)
    fits = tuple(fit_axis(c[:, k], v[:, k], h, config, axis) for k, axis in enumerate(AXIS_NAMES))
    horizontal = [f.response_time for f in fits[:2] if f.response_time is not None]
    horizontal_delays = [f.delay for f in fits[:2] if f.delay is not None]
    equivalent = [f.equivalent_lag for f in fits[:2] if f.equivalent_lag is not None]
    vertical_delay = fits[2].delay
    delay = max(horizontal_delays) if horizontal_delays else vertical_delay
    return VehicleIdentification(
        axes=fits,
        samples=len(c),
        sample_time=h,
        resampled=resampled,
        horizontal_response_time=sum(horizontal) / len(horizontal) if horizontal else None,
        vertical_response_time=fits[2].response_time,
        command_delay=delay,
        vertical_command_delay=vertical_delay,
        equivalent_horizontal_response_time=(
            sum(equivalent) / len(equivalent) if equivalent else None
        ),
        equivalent_vertical_response_time=fits[2].equivalent_lag,
        warnings=_warnings(fits, config),
    )


def _warnings(fits: tuple[AxisFit, ...], config: IdentificationConfig) -> tuple[str, ...]:
    """What the user should know about the combined values: x and y response times or delays
    that differ, a horizontal value from one axis only."""
    warnings = []
    horizontal = [f.response_time for f in fits[:2] if f.response_time is not None]
    if len(horizontal) == 2 and abs(horizontal[0] - horizontal[1]) > (
        config.max_horizontal_mismatch * sum(horizontal) / 2.0
    ):
        warnings.append(
            f"the x and y response times differ by more than {config.max_horizontal_mismatch:.0%}"
            f" of their mean (x {horizontal[0]:.3f} s, y {horizontal[1]:.3f} s): one "
            "horizontal_response_time does not describe both; the mean is given"
        )
    if len(horizontal) == 1:
        unusable = next(f for f in fits[:2] if not f.usable)
        warnings.append(
            f"horizontal_response_time is from one axis only ({unusable.axis}: {unusable.message})"
        )
    delays = [f.delay for f in fits[:2] if f.delay is not None]
    if len(delays) == 2 and max(delays) - min(delays) > config.max_delay_spread:
        spread = ", ".join(f"{f.axis} {f.delay:.3f} s" for f in fits[:2] if f.delay is not None)
        warnings.append(
            f"the x and y delays differ by more than {config.max_delay_spread:g} s ({spread}): "
            "command_delay is the larger, so the other axis acts earlier than the plan assumes"
        )
    return tuple(warnings)
