"""The UAV's prediction model: a per-axis triple integrator driven by jerk (paper eq. 5-7).

State (12,), world frame ENU, SI units::

    [x, vx, ax, y, vy, ay, z, vz, az, heading, heading_rate, heading_acc]
     m  m/s m/s^2 ...                          rad  rad/s        rad/s^2

Input (4,): the jerks ``[jx, jy, jz, j_heading]`` [m/s^3, rad/s^3].

Discrete model (Euler approximation of particle kinematics, exact for piecewise-constant jerk)::

    x[k+1] = D x[k] + E u[k],   D = I4 (x) D',   E = I4 (x) E'
    D' = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]],   E' = [dt^3/6, dt^2/2, dt]^T

The heading state is continuous (not wrapped): predicted headings may leave [-pi, pi).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.control.horizon_kernels import rollout

#: The four independent axes of the model, in state order.
AXES: tuple[str, ...] = ("x", "y", "z", "heading")


class UavState(IntEnum):
    """Index of each entry of the 12-state vector (the one definition of the layout)."""

    X = 0  # [m]
    VX = 1  # [m/s]
    AX = 2  # [m/s^2]
    Y = 3
    VY = 4
    AY = 5
    Z = 6
    VZ = 7
    AZ = 8
    HEADING = 9  # [rad], continuous
    HEADING_RATE = 10  # [rad/s]
    HEADING_ACC = 11  # [rad/s^2]


#: Names of the 12 state entries, in order.
STATE_NAMES: tuple[str, ...] = tuple(entry.name.lower() for entry in UavState)
N_AXES = 4
AXIS_ORDER = 3
N_STATES = N_AXES * AXIS_ORDER
N_INPUTS = N_AXES
#: Column index of each axis' position / velocity / acceleration in the state.
POSITION = np.arange(0, N_STATES, AXIS_ORDER)
VELOCITY = POSITION + 1
ACCELERATION = POSITION + 2


def axis_matrices(dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(D', E')`` of one axis for the step ``dt`` [s] (paper eq. 6-7): shapes (3, 3), (3,)."""
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be a finite positive step [s], got {dt}")
    d_axis = np.array([[1.0, dt, dt**2 / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    e_axis = np.array([dt**3 / 6.0, dt**2 / 2.0, dt])
    return d_axis, e_axis


@dataclass(frozen=True)
class TripleIntegratorModel:
    """The 12-state UAV model ``x[k+1] = D x[k] + E u[k]`` with step ``dt`` [s]; ``d_axis``,
    ``e_axis`` are one axis' D' (3, 3) and E' (3,)."""

    dt: float
    D: NDArray[np.float64] = field(init=False, repr=False)
    E: NDArray[np.float64] = field(init=False, repr=False)
    d_axis: NDArray[np.float64] = field(init=False, repr=False)
    e_axis: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        d_axis, e_axis = axis_matrices(self.dt)
        object.__setattr__(self, "d_axis", d_axis)
        object.__setattr__(self, "e_axis", e_axis)
        object.__setattr__(self, "D", np.kron(np.eye(N_AXES), d_axis))
        object.__setattr__(self, "E", np.kron(np.eye(N_AXES), e_axis.reshape(AXIS_ORDER, 1)))

    def step(self, state: ArrayLike, jerk: ArrayLike) -> NDArray[np.float64]:
        """One step: state (12,), jerk (4,) -> next state (12,)."""
        return self.D @ np.asarray(state, dtype=float) + self.E @ np.asarray(jerk, dtype=float)

    def rollout(self, state: ArrayLike, inputs: ArrayLike, horizon: int) -> NDArray[np.float64]:
        """Predicted states x[1..horizon] (horizon, 12) from ``state`` x[0].

        ``inputs`` (m, 4) are u[0..m-1]; the last one is held for the remaining steps (move
        blocking, paper: inputs after the control horizon equal the last one).
        """
        inputs = np.asarray(inputs, dtype=float)
        if inputs.ndim != 2 or inputs.shape[1] != N_INPUTS or inputs.shape[0] == 0:
            raise ValueError(
                f"inputs must have shape (m, {N_INPUTS}) with m >= 1, got {inputs.shape}"
            )
        state = np.asarray(state, dtype=float)
        if state.shape != (N_STATES,):
            raise ValueError(f"state must have shape ({N_STATES},), got {state.shape}")
        states = np.empty((horizon, N_STATES))
        rollout(self.d_axis, self.e_axis, state, inputs, states)
        return states
