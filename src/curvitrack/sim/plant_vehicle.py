"""What the vehicles on the rigid-body plant share: reading the plant's state
(:class:`PlantVehicle`).

:class:`~curvitrack.sim.uav_simulator.UAVSimulator` (``mrs``) and
:class:`~curvitrack.sim.px4_velocity.Px4VelocityVehicle` (``px4-velocity``) fly the same
:class:`~curvitrack.sim.quadrotor.Quadrotor` under different controllers; their true state, in
the :class:`~curvitrack.sim.vehicle.SimulatedVehicle` protocol's terms and in the MPC's layout,
is read here. World frame ENU, SI units.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from curvitrack.control.uav_model import ACCELERATION, N_STATES, POSITION, VELOCITY
from curvitrack.sim.quadrotor import Quadrotor, QuadrotorState
from curvitrack.sim.uav_kernels import (
    STATE_ACCELERATION,
    STATE_BODY_RATES,
    STATE_HEADING_ACCELERATION,
    STATE_HEADING_RATE,
    STATE_POSITION,
    STATE_TIME,
    STATE_VELOCITY,
    heading_of,
)
from curvitrack.sim.vehicle_inputs import checked_until

#: the plant state's entries in the MPC's layout; the heading's place is filled by heading_of
_MPC_STATE_FROM_PLANT = np.empty(N_STATES, dtype=np.intp)
_MPC_STATE_FROM_PLANT[POSITION] = (*range(STATE_POSITION, STATE_POSITION + 3), STATE_TIME)
_MPC_STATE_FROM_PLANT[VELOCITY] = (*range(STATE_VELOCITY, STATE_VELOCITY + 3), STATE_HEADING_RATE)
_MPC_STATE_FROM_PLANT[ACCELERATION] = (
    *range(STATE_ACCELERATION, STATE_ACCELERATION + 3),
    STATE_HEADING_ACCELERATION,
)


class PlantVehicle:
    """The state of a vehicle flying :attr:`quadrotor` (set by the subclass); the properties
    are copies, changing them does not change the plant."""

    quadrotor: Quadrotor

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.quadrotor.time

    @property
    def position(self) -> NDArray[np.float64]:
        """(3,) position of the UAV's origin [m]."""
        return self.quadrotor.position.copy()

    @property
    def velocity(self) -> NDArray[np.float64]:
        """(3,) velocity [m/s]."""
        return self.quadrotor.velocity.copy()

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3) attitude R_wb (body to world)."""
        return self.quadrotor.rotation.copy()

    @property
    def body_rates(self) -> NDArray[np.float64]:
        """(3,) body angular rates [rad/s]."""
        return self.quadrotor.array[STATE_BODY_RATES : STATE_BODY_RATES + 3].copy()

    @property
    def state(self) -> QuadrotorState:
        """Snapshot of the plant's state."""
        return self.quadrotor.state

    def mpc_state(self) -> NDArray[np.float64]:
        """The true state (12,), layout :class:`~curvitrack.control.uav_model.UavState` (world
        ENU, SI), from the plant's state (acceleration: the last plant step's)."""
        s = self.quadrotor.array
        state = s[_MPC_STATE_FROM_PLANT]
        state[POSITION[3]] = heading_of(s)
        return state

    def checked_until(self, until_t: float) -> float:
        """``until_t`` [s] as a float, checked for an :meth:`advance`: finite, not before
        :attr:`time` (InputError otherwise)."""
        return checked_until(until_t, self.quadrotor.time, 1e-12)
