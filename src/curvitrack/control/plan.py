"""The MPC's plan as a trajectory in time: its full-state samples and its state at any time.

A solve of :class:`~curvitrack.control.mpc.LandingMPC` from the state ``x_0`` at time ``t_0``
plans the jerks ``u_0 .. u_{Mc-1}`` (the last held) of the triple integrator (paper eq. 5-7,
:mod:`curvitrack.control.uav_model`); its states ``x_m`` lie at ``t_0 + m dt_p``. :class:`Plan`
keeps it and gives its state at any later time (:meth:`Plan.state_at`: the integrator stepped
exactly, also between the steps), and :class:`PlanSample` is that state as a full-state
reference (position, velocity, acceleration, heading, heading rate), the form MRS's trackers,
PX4's ``setpoint_raw`` and SE(3) controllers take (docs/mission.md, "Vehicle interfaces").
World frame ENU, SI units.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from curvitrack.control.uav_model import (
    ACCELERATION,
    AXIS_ORDER,
    N_AXES,
    POSITION,
    VELOCITY,
    UavState,
    axis_matrices,
)


@dataclass(frozen=True)
class PlanSample:
    """The plan's state at time ``t`` as a full-state reference (world ENU, SI units).

    Attributes:
        t: the time the sample is for [s].
        position, velocity, acceleration: (3,) [m], [m/s], [m/s^2].
        heading: [rad], continuous (not wrapped); heading_rate [rad/s]; heading_acceleration
            [rad/s^2].
    """

    t: float
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    heading: float
    heading_rate: float
    heading_acceleration: float = 0.0

    def with_vertical(self, other: PlanSample) -> PlanSample:
        """This sample with ``other``'s z position, velocity and acceleration (the plan's
        vertical state at another time: a vertical axis with its own command delay)."""
        position, velocity, acceleration = (
            self.position.copy(), self.velocity.copy(), self.acceleration.copy()
        )  # fmt: skip
        position[2], velocity[2], acceleration[2] = (
            other.position[2], other.velocity[2], other.acceleration[2]
        )  # fmt: skip
        return dataclasses.replace(
            self, position=position, velocity=velocity, acceleration=acceleration
        )

    @classmethod
    def of_state(cls, t: float, state: NDArray[np.float64]) -> PlanSample:
        """The sample of a (12,) state in the MPC layout at ``t`` [s]."""
        return cls(
            t=float(t),
            position=state[POSITION[:3]].copy(),
            velocity=state[VELOCITY[:3]].copy(),
            acceleration=state[ACCELERATION[:3]].copy(),
            heading=float(state[UavState.HEADING]),
            heading_rate=float(state[UavState.HEADING_RATE]),
            heading_acceleration=float(state[UavState.HEADING_ACC]),
        )


@dataclass(frozen=True)
class Plan:
    """One MPC solution as a trajectory: from ``state`` (12,) at ``t0`` [s] under ``inputs``
    (Mc, 4) jerks held for ``dt`` [s] each (the last one held on), with ``states`` (Mp, 12) its
    rollout at ``t0 + m dt``, m = 1 .. Mp."""

    t0: float
    state: NDArray[np.float64]
    inputs: NDArray[np.float64]
    states: NDArray[np.float64]
    dt: float

    @property
    def end(self) -> float:
        """The time of the plan's last state [s]."""
        return self.t0 + self.dt * len(self.states)

    def state_at(self, t: float) -> NDArray[np.float64]:
        """The plan's (12,) state at ``t`` [s], ``t0 <= t``: its state at the last step before
        ``t`` stepped on exactly by the jerk it holds there (after the plan's end, the last jerk
        held on)."""
        elapsed = max(float(t) - self.t0, 0.0)
        steps = min(math.floor(elapsed / self.dt + 1e-9), len(self.states))
        rest = elapsed - steps * self.dt
        state = self.state if steps == 0 else self.states[steps - 1]
        if rest <= 1e-12:
            return state.copy()
        jerk = self.inputs[min(steps, len(self.inputs) - 1)]
        d_axis, e_axis = axis_matrices(rest)
        out = np.empty_like(state)
        for axis in range(N_AXES):
            block = slice(AXIS_ORDER * axis, AXIS_ORDER * (axis + 1))
            out[block] = d_axis @ state[block] + e_axis * jerk[axis]
        return out

    def sample(self, t: float) -> PlanSample:
        """:meth:`state_at` as a :class:`PlanSample`."""
        return PlanSample.of_state(t, self.state_at(t))
