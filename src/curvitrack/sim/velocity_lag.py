"""The ``velocity-lag`` vehicle: a kinematic UAV whose velocity follows the command through a
first-order lag behind a pure delay (:class:`VelocityLagVehicle`, a
:class:`~curvitrack.sim.vehicle.SimulatedVehicle`).

Per world axis i (x, y: tau_h; z: tau_v) and for the heading rate r (tau_psi):

    dv_i/dt = (c_i(t - d) - v_i) / tau_i,    dr/dt = (c_r(t - d) - r) / tau_psi,

where the command in force at time s is the latest issued at or before s - d (before the first
one takes effect, the initial velocity and a zero heading rate: the vehicle was in steady
state). The command is piecewise constant between the times it changes, so each piece is
integrated exactly: with e = exp(-h / tau) over a piece of length h,

    v(t + h) = c + (v - c) e,    p(t + h) = p + c h + (v - c) tau (1 - e),

the same for the heading rate and the heading. The acceleration is dv/dt = (c - v) / tau
exactly. Attitude: body z along a + g e3 (the thrust a multirotor needs for this acceleration),
the heading as its ZYX yaw (:func:`thrust_attitude`), so the camera tilts as a real
multirotor's would; the body rates are the rotation between two :meth:`advance` ends over their
interval. World frame ENU, SI units. Parameters: :class:`~curvitrack.sim.vehicle_config.
VelocityLagConfig`.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from curvitrack.configbase import require_finite
from curvitrack.control.plan import PlanSample
from curvitrack.control.uav_model import ACCELERATION, N_STATES, POSITION, VELOCITY
from curvitrack.geometry import wrap_to_pi
from curvitrack.sim.vehicle import VehicleStart
from curvitrack.sim.vehicle_config import VelocityLagConfig
from curvitrack.sim.vehicle_inputs import checked_command, checked_until

#: a time within this of another is the same instant [s]
_TIME_EPS = 1e-12


def thrust_attitude(
    acceleration: NDArray[np.float64], gravity: float, heading: float
) -> NDArray[np.float64]:
    """R_wb (3, 3) with body z b3 along ``acceleration`` + g e3 and ZYX yaw ``heading`` [rad]:
    b1 = y_c x b3 / |y_c x b3| with y_c = (-sin, cos, 0) (so b1 lies in the vertical plane of
    the heading), b2 = b3 x b1 (Mellinger and Kumar 2011, eq. 6-7)."""
    thrust = np.array([acceleration[0], acceleration[1], acceleration[2] + gravity], dtype=float)
    b3 = thrust / np.linalg.norm(thrust)
    b1 = np.cross([-math.sin(heading), math.cos(heading), 0.0], b3)
    b1 /= np.linalg.norm(b1)
    return np.column_stack([b1, np.cross(b3, b1), b3])


class VelocityLagVehicle:
    """The kinematic UAV of the module docstring.

    Args:
        config: the time constants and the delay.
        gravity: [m/s^2], for the attitude.
        start: where it starts (its velocity held until the first command takes effect).
    """

    def __init__(
        self,
        config: VelocityLagConfig | None = None,
        gravity: float = 9.80665,
        start: VehicleStart | None = None,
    ) -> None:
        self.config = c = config or VelocityLagConfig()
        self.gravity = require_finite("gravity", gravity, positive=True)
        self._tau = np.array(
            [c.horizontal_time_constant, c.horizontal_time_constant, c.vertical_time_constant]
        )
        self._time = 0.0
        at = start or VehicleStart()
        self._position = at.position.copy()
        self._velocity = at.velocity.copy()
        self._acceleration = np.zeros(3)
        self._heading = float(wrap_to_pi(at.heading))
        self._heading_rate = 0.0
        self._heading_acceleration = 0.0
        self._rotation = thrust_attitude(self._acceleration, self.gravity, self._heading)
        self._body_rates = np.zeros(3)
        #: (time it takes effect [s], velocity [m/s] (3,), heading rate [rad/s]), in time order;
        #: the first entry is the one in force
        self._commands: deque[tuple[float, NDArray[np.float64], float]] = deque(
            [(-math.inf, self._velocity.copy(), 0.0)]
        )
        self._last_issued = -math.inf

    # ----------------------------------------------------------------- the protocol
    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self._time

    @property
    def position(self) -> NDArray[np.float64]:
        """(3,) position [m] (a copy)."""
        return self._position.copy()

    @property
    def velocity(self) -> NDArray[np.float64]:
        """(3,) velocity [m/s] (a copy)."""
        return self._velocity.copy()

    @property
    def acceleration(self) -> NDArray[np.float64]:
        """(3,) acceleration dv/dt [m/s^2] (a copy)."""
        return self._acceleration.copy()

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3) attitude R_wb (a copy; module docstring)."""
        return self._rotation.copy()

    @property
    def body_rates(self) -> NDArray[np.float64]:
        """(3,) body rates [rad/s] over the last :meth:`advance` (a copy)."""
        return self._body_rates.copy()

    def command(
        self,
        t: float,
        velocity: ArrayLike,
        heading_rate: float,
        reference: PlanSample | None = None,
    ) -> None:
        """The command issued at ``t`` [s]: world velocity [m/s] (3,), heading rate [rad/s];
        it takes effect at ``t + delay`` (``reference`` is not used).

        Raises:
            InputError: a value that is not finite, a velocity not of shape (3,), or ``t``
                before the previous command's time.
        """
        time, target, rate = checked_command(t, self._last_issued, velocity, heading_rate)
        effective = time + self.config.delay
        while len(self._commands) > 1 and self._commands[-1][0] >= effective - _TIME_EPS:
            self._commands.pop()  # issued at the same instant: the later one counts
        self._commands.append((effective, target, rate))
        self._last_issued = time
        self._drop_passed()

    def advance(self, until_t: float) -> None:
        """Integrate exactly to ``until_t`` [s] (module docstring).

        Raises:
            InputError: ``until_t`` not finite or before :attr:`time`.
        """
        until = checked_until(until_t, self._time, _TIME_EPS)
        start, before = self._time, self._rotation
        while self._time < until - _TIME_EPS:
            self._drop_passed()
            _, target, rate = self._commands[0]
            end = until if len(self._commands) == 1 else min(until, self._commands[1][0])
            self._integrate(max(end - self._time, 0.0), target, rate)
            self._time = end
        self._time = max(self._time, until)
        self._rotation = thrust_attitude(self._acceleration, self.gravity, self._heading)
        if self._time > start:
            turn = Rotation.from_matrix(before.T @ self._rotation).as_rotvec()
            self._body_rates = turn / (self._time - start)

    def mpc_state(self) -> NDArray[np.float64]:
        """The true state (12,), layout :class:`~curvitrack.control.uav_model.UavState`."""
        state = np.empty(N_STATES)
        state[POSITION] = (*self._position, self._heading)
        state[VELOCITY] = (*self._velocity, self._heading_rate)
        state[ACCELERATION] = (*self._acceleration, self._heading_acceleration)
        return state

    # ----------------------------------------------------------------- the model
    def _drop_passed(self) -> None:
        """Forget the commands superseded by one in force at :attr:`time`."""
        while len(self._commands) > 1 and self._commands[1][0] <= self._time + _TIME_EPS:
            self._commands.popleft()

    def _integrate(self, h: float, target: NDArray[np.float64], rate: float) -> None:
        """Advance the state by ``h`` [s] under a constant command (module docstring)."""
        tau = self._tau
        decay = np.exp(-h / tau)
        gap = self._velocity - target
        self._position += target * h + gap * tau * (1.0 - decay)
        self._velocity = target + gap * decay
        self._acceleration = (target - self._velocity) / tau
        tau_r = self.config.heading_time_constant
        decay_r = math.exp(-h / tau_r)
        gap_r = self._heading_rate - rate
        heading = self._heading + rate * h + gap_r * tau_r * (1.0 - decay_r)
        self._heading = float(wrap_to_pi(heading))
        self._heading_rate = rate + gap_r * decay_r
        self._heading_acceleration = (rate - self._heading_rate) / tau_r
