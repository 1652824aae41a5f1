"""The checks a simulated vehicle makes of its inputs (:class:`~curvitrack.sim.vehicle.
SimulatedVehicle`'s ``command`` and ``advance``), written once for every vehicle interface.
World frame ENU, SI units; every failure is an :class:`~curvitrack.errors.InputError` that names
the value.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.checks import as_finite
from curvitrack.configbase import require_finite
from curvitrack.errors import InputError


def checked_command(
    t: float, previous: float, velocity: ArrayLike, heading_rate: float
) -> tuple[float, NDArray[np.float64], float]:
    """A velocity command issued at ``t`` [s] as (time [s], world velocity [m/s] (3,), a copy,
    heading rate [rad/s]), checked against the time ``previous`` [s] of the command before it
    (-inf or NaN before the first).

    Raises:
        InputError: a value that is not finite, a velocity not of shape (3,), or ``t`` before
            ``previous``.
    """
    time = require_finite("t", t)
    if time < previous:
        raise InputError(f"command time {time} s is before the previous one {previous} s")
    target = as_finite("velocity", velocity, (3,)).copy()
    rate = require_finite("heading_rate", heading_rate)
    return time, target, rate


def checked_until(until_t: float, time: float, tolerance: float) -> float:
    """The end ``until_t`` [s] of an ``advance`` as a float: finite and not before the vehicle's
    simulated time ``time`` [s] by more than ``tolerance`` [s].

    Raises:
        InputError: ``until_t`` not finite or before ``time - tolerance``.
    """
    until = require_finite("until_t", until_t)
    if until < time - tolerance:
        raise InputError(f"until_t {until} s is before the simulated time {time} s")
    return until
