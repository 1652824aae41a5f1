"""Condensed prediction matrices of one axis of the triple integrator, with move blocking.

For one axis with sub-state ``s = [p, v, a]`` and jerk inputs ``U = [u_0 .. u_{Mc-1}]`` (the last
one held for steps Mc .. Mp-1, paper eq. 8), the predicted sub-states ``s_1 .. s_Mp`` are

    s_m = Phi[m] s_0 + Gamma[m] U,        m = 1 .. Mp

with ``Phi`` (Mp, 3, 3) and ``Gamma`` (Mp, 3, Mc). All four axes share D' and E', so one
:class:`AxisPrediction` serves the whole UAV. ``difference`` maps U to the input changes
``h_k = u_k - u_{k-1}`` (k = 0 .. Mc-1; u_{-1} = the previous input enters via ``first``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from curvitrack.control.uav_model import AXIS_ORDER, axis_matrices


@dataclass(frozen=True)
class AxisPrediction:
    """Prediction matrices of one axis: ``s_m = phi[m-1] s_0 + gamma[m-1] U``.

    Attributes:
        phi: (Mp, 3, 3) free response.
        gamma: (Mp, 3, Mc) forced response to the jerks U (held after Mc).
        difference: (Mc, Mc) matrix with ``h = difference @ U - first * u_prev``.
        first: (Mc,) unit vector e_0.
    """

    phi: NDArray[np.float64]
    gamma: NDArray[np.float64]
    difference: NDArray[np.float64]
    first: NDArray[np.float64]

    @property
    def prediction_horizon(self) -> int:
        return self.phi.shape[0]

    @property
    def control_horizon(self) -> int:
        return self.gamma.shape[2]


def build_axis_prediction(
    dt: float, prediction_horizon: int, control_horizon: int
) -> AxisPrediction:
    """Condense one axis for step ``dt`` [s], horizon Mp and control horizon Mc <= Mp."""
    if not 1 <= control_horizon <= prediction_horizon:
        raise ValueError(
            "need 1 <= control_horizon <= prediction_horizon, "
            f"got {control_horizon}, {prediction_horizon}"
        )
    d_axis, e_axis = axis_matrices(dt)
    phi = np.empty((prediction_horizon, AXIS_ORDER, AXIS_ORDER))
    gamma = np.zeros((prediction_horizon, AXIS_ORDER, control_horizon))
    phi_k = np.eye(AXIS_ORDER)
    gamma_k = np.zeros((AXIS_ORDER, control_horizon))
    for k in range(prediction_horizon):
        phi_k = d_axis @ phi_k
        gamma_k = d_axis @ gamma_k
        gamma_k[:, min(k, control_horizon - 1)] += e_axis
        phi[k] = phi_k
        gamma[k] = gamma_k
    difference = np.eye(control_horizon) - np.eye(control_horizon, k=-1)
    first = np.zeros(control_horizon)
    first[0] = 1.0
    return AxisPrediction(phi=phi, gamma=gamma, difference=difference, first=first)
