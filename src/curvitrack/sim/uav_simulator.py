"""The simulated UAV: :class:`~curvitrack.sim.quadrotor.Quadrotor` plant driven by the MRS-like
:class:`~curvitrack.sim.inner_loop.InnerLoop`, each at its own rate.

The closed loop (MPC at 20-50 Hz) calls :meth:`UAVSimulator.command` with a world-frame velocity
and heading-rate reference, then :meth:`UAVSimulator.advance` to the next MPC time; it reads
:meth:`UAVSimulator.mpc_state` (the MPC's 12-state vector, paper eq. for the UAV model) or
:attr:`UAVSimulator.state`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.configbase import require_finite
from curvitrack.control.constraints import ConstraintSet
from curvitrack.control.uav_model import ACCELERATION, N_STATES, POSITION, VELOCITY
from curvitrack.errors import InputError
from curvitrack.sim.inner_loop import FullStateReference, InnerLoop
from curvitrack.sim.quadrotor import Quadrotor, QuadrotorState
from curvitrack.sim.quadrotor_config import UAVSimConfig


class UAVSimulator:
    """Plant + inner loop, stepped at ``config.plant_dt``; controller at ``config.controller.rate``.

    Args:
        config: plant, tracker and controller configs (defaults: T650 class, 3.6 kg).
        limits: the constraint set of the reference tracker (default: the MRS 'fast' set).
        initial_position: [m] (3,), world ENU; the UAV starts level at hover thrust.
        initial_heading: [rad].
        initial_velocity: [m/s] (3,), world ENU; at rest by default.
    """

    def __init__(
        self,
        config: UAVSimConfig | None = None,
        limits: ConstraintSet | None = None,
        initial_position: ArrayLike = (0.0, 0.0, 0.0),
        initial_heading: float = 0.0,
        initial_velocity: ArrayLike = (0.0, 0.0, 0.0),
    ) -> None:
        self.config = config or UAVSimConfig()
        self.quadrotor = Quadrotor(
            self.config.quadrotor, initial_position, initial_heading, initial_velocity
        )
        self.inner_loop = InnerLoop(self.config, limits)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.quadrotor.time

    def command(self, t: float, velocity: ArrayLike, heading_rate: float) -> None:
        """The MPC's reference at ``t`` [s]: world velocity [m/s] (3,), heading rate [rad/s]."""
        self.inner_loop.set_reference(t, velocity, heading_rate)

    def advance(self, until_t: float) -> None:
        """Step plant and inner loop until simulated time ``until_t`` [s] (a last shorter step
        lands on it exactly).

        Raises:
            InputError: if ``until_t`` is not finite or lies before the current time.
        """
        until_t = require_finite("until_t", until_t)
        quad, loop, dt = self.quadrotor, self.inner_loop, self.config.plant_dt
        if until_t < quad.time - 1e-12:
            raise InputError(f"until_t {until_t} s is before the simulated time {quad.time} s")
        steps = math.floor((until_t - quad.time) / dt + 1e-9)
        for _ in range(steps):
            position, velocity, rotation, rates, _ = quad.flat_state()
            quad.step(dt, loop.update_flat(quad.time, position, velocity, rotation, rates))
        rest = until_t - quad.time
        if rest > 1e-9:
            position, velocity, rotation, rates, _ = quad.flat_state()
            quad.step(rest, loop.update_flat(quad.time, position, velocity, rotation, rates))
        quad.time = max(quad.time, until_t)

    @property
    def state(self) -> QuadrotorState:
        """Snapshot of the plant's state."""
        return self.quadrotor.state

    @property
    def reference(self) -> FullStateReference:
        """The tracker's current full-state reference."""
        return self.inner_loop.reference

    def mpc_state(self) -> NDArray[np.float64]:
        """The MPC's state estimate (12,), layout :class:`~curvitrack.control.uav_model.UavState`
        (world ENU, SI), from the true plant state."""
        position, velocity, acceleration, heading, rate, rate_change = (
            self.quadrotor.flat_kinematics()
        )
        state = np.empty(N_STATES)
        state[POSITION] = (*position, heading)
        state[VELOCITY] = (*velocity, rate)
        state[ACCELERATION] = (*acceleration, rate_change)
        return state
