"""A velocity step test of a simulated vehicle interface, logged for system identification
(:func:`fly_step_test`, :func:`write_step_test_csv`).

The vehicle of ``ChaseConfig.vehicle_interface`` (:func:`~curvitrack.sim.vehicles.make_vehicle`)
starts hovering, level, at ``StepTestConfig.start_height`` and first hovers for ``settle``; then,
per axis in ``axes`` and per amplitude A in ``amplitudes``, it is commanded A m/s along that
world axis for ``hold`` seconds and 0 m/s for ``hold`` seconds (heading rate 0 throughout). The
command is issued and the velocity sampled at ``rate``: row k holds t_k = k / rate, the command
issued at t_k (the one in force from t_k on) and the velocity at t_k, before that command acts
(with ``ChaseConfig.odometry``'s velocity noise, from the generator of ``seed``). No world:
no ground, waves or wind.

The log is the format of ``curvitrack identify-vehicle`` (:mod:`curvitrack.io.velocity_log`):
``t,command_vx,command_vy,command_vz,vx,vy,vz`` in seconds and m/s, world ENU.

:func:`measure_response_times` gives an interface's equivalent first-order lags, the numbers the
autopilot is told of the ``mrs`` and ``px4-velocity`` vehicles (``MrsInterfaceConfig``,
``Px4VelocityConfig``): the :data:`RESPONSE_STEPS` test (steps of +-1 m/s, inside every
interface's speed and acceleration limits) and per axis the tau of the least-squares fit of a
delay-free lag, dv/dt = (c - v) / tau, to it (:func:`equivalent_lags`:
:func:`~curvitrack.control.vehicle_identification.equivalent_lag`, the alternative that
``identify-vehicle`` prints beside its lag-and-delay fit).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from curvitrack.configbase import Config, require_finite
from curvitrack.control.uav_model import VELOCITY
from curvitrack.control.vehicle_identification import equivalent_lag
from curvitrack.control.vehicle_identification_config import IdentificationConfig
from curvitrack.errors import InputError
from curvitrack.io.table import write_table
from curvitrack.io.velocity_log import COMMAND_COLUMNS, MEASURED_COLUMNS, VelocityLog
from curvitrack.sim.chase_config import ChaseConfig
from curvitrack.sim.odometry import OdometryConfig, OdometryNoise
from curvitrack.sim.vehicles import make_vehicle

StepAxis = Literal["x", "y", "z"]
_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


class StepTestConfig(Config):
    """The step sequence of :func:`fly_step_test` (module docstring)."""

    amplitudes: tuple[float, ...] = Field(
        (1.0, -1.0, 2.0, -2.0),
        min_length=1,
        description="[m/s] the commanded velocities, each from hover and back to 0; within the "
        "MRS fast set (8 m/s horizontal, 4 m/s vertical; PX4's default descent limit 1.5 m/s "
        "cuts the -2 m/s step, which an identification should see)",
    )
    hold: float = Field(
        3.5,
        gt=0.0,
        description="[s] each step and each return to 0 is held this long: several response "
        "times of every interface (up to ~0.7 s), so each settles",
    )
    axes: tuple[StepAxis, ...] = Field(
        ("x", "y", "z"), min_length=1, description="the world axes stepped, in this order"
    )
    settle: float = Field(1.0, ge=0.0, description="[s] hover before the first step")
    start_height: float = Field(
        50.0, description="[m] start height; the test has no ground, so only for the log's look"
    )


def step_sequence(test: StepTestConfig, rate: float) -> NDArray[np.float64]:
    """(N, 3) velocity command [m/s] of each sample at ``rate`` [Hz] (module docstring)."""
    hold = round(test.hold * rate)
    if hold < 2:
        raise InputError(
            f"rate: {rate:g} Hz gives {hold} sample(s) per held step of {test.hold:g} s; "
            "need at least 2"
        )
    rows = [np.zeros((round(test.settle * rate), 3))]
    for axis in test.axes:
        for amplitude in test.amplitudes:
            step = np.zeros((2 * hold, 3))
            step[:hold, _AXIS_INDEX[axis]] = amplitude
            rows.append(step)
    return np.concatenate(rows)


def fly_step_test(
    config: ChaseConfig,
    *,
    rate: float = 50.0,
    seed: int = 0,
    test: StepTestConfig | None = None,
) -> VelocityLog:
    """Fly the step test (module docstring) on ``config``'s vehicle interface.

    Args:
        config: the vehicle (``vehicle_interface`` and its configs, ``uav``, the MPC's
            constraint set for ``mrs``) and the odometry noise (``odometry``); the rest of the
            chase is not used.
        rate: command and sample rate [Hz], > 0 (a held step must span >= 2 samples).
        seed: the odometry noise's seed (no effect without noise).
        test: the step sequence (default :class:`StepTestConfig`).

    Returns:
        The log: ``t`` [s] from 0, ``command`` and ``velocity`` (N, 3) [m/s], world ENU.

    Raises:
        InputError: a rate that is not a positive number, or too slow for the held steps.
    """
    rate = require_finite("rate", rate, positive=True)
    test = test or StepTestConfig()
    commands = step_sequence(test, rate)
    vehicle = make_vehicle(config, (0.0, 0.0, test.start_height), 0.0, (0.0, 0.0, 0.0))
    noise = OdometryNoise(config.odometry, seed)
    t = np.arange(len(commands)) / rate
    velocity = np.empty_like(commands)
    for k, command in enumerate(commands):
        vehicle.command(t[k], command, 0.0)
        velocity[k] = noise.reported(vehicle.mpc_state())[VELOCITY[:3]]
        vehicle.advance((k + 1) / rate)
    return VelocityLog(t=t, command=commands, velocity=velocity)


def write_step_test_csv(log: VelocityLog, path: str | Path) -> Path:
    """Write ``log`` as the CSV ``curvitrack identify-vehicle`` reads (module docstring),
    atomically; returns the path."""
    columns = {"t": log.t}
    for k, name in enumerate(COMMAND_COLUMNS):
        columns[name] = log.command[:, k]
    for k, name in enumerate(MEASURED_COLUMNS):
        columns[name] = log.velocity[:, k]
    return write_table(path, columns)


#: the step test of :func:`measure_response_times` (module docstring)
RESPONSE_STEPS = StepTestConfig(amplitudes=(1.0, -1.0))
#: the largest tau [s] the fit of :func:`equivalent_lags` considers, and its tolerance [s]
#: the equivalent-lag fit: tau in [0, 5] s to 1e-5 s
_EQUIVALENT_FIT = IdentificationConfig(max_response_time=5.0, response_time_tolerance=1e-5)


def equivalent_lags(log: VelocityLog) -> tuple[float, float, float]:
    """Per world axis x, y, z, the tau [s] of the delay-free first-order lag whose response to
    the log's command (zero-order hold) fits its velocity best in least squares; ``log`` on a
    uniform grid, as :func:`fly_step_test` writes it."""
    step = float(log.t[1] - log.t[0])
    x, y, z = (
        equivalent_lag(log.command[:, k], log.velocity[:, k], step, _EQUIVALENT_FIT)
        for k in range(3)
    )
    return x, y, z


def measure_response_times(config: ChaseConfig) -> tuple[float, float]:
    """(horizontal, vertical) equivalent lag [s] of ``config``'s vehicle interface: the mean of
    x and y, and z, of :func:`equivalent_lags` of the :data:`RESPONSE_STEPS` test (module
    docstring; without odometry noise)."""
    quiet = config.model_copy(update={"odometry": OdometryConfig()})
    tau_x, tau_y, tau_z = equivalent_lags(fly_step_test(quiet, test=RESPONSE_STEPS))
    return (tau_x + tau_y) / 2.0, tau_z
