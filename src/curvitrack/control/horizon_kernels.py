"""Compiled arithmetic of the triple integrator over the MPC's horizon (docs/mpc.md, "Solver").

The per-solve work of :class:`~curvitrack.control.mpc.LandingMPC` around its QPs, as
recursions over the Mp steps instead of products with the condensed (3 Mp, Mc) matrices:

- :func:`rollout`: the predicted states ``x_1 .. x_Mp`` of a jerk sequence (paper eq. 5-7,
  ``x_{m+1} = D x_m + E u_min(m, Mc-1)``, per axis ``D'`` (3, 3) and ``E'`` (3,)); with zero
  jerks, the free response.
- :func:`rollout_adjoint`: its transpose, ``g = Gamma' y`` for per-step weights ``y`` (Mp, 12):
  the gradient of ``sum_m y_m' x_m`` with respect to the jerks, by the backward recursion
  ``lambda_m = y_m + D' lambda_{m+1}``, ``g_k += E' lambda_m`` for the step m that applies u_k.
- :func:`qp_terms`: the four axis QPs' linear terms (paper eq. 8-10) and speed / acceleration
  row bounds for the free response from the current state.
- :func:`plan_violation`, :func:`roll_plan`: the plan's largest bound violation.

The speed and acceleration rows bound the vehicle's command and its rate, which for a vehicle
whose velocity lags its command (a per-axis response time) are not the planned velocity and
acceleration (:func:`row_bounds`).

Each recursion costs O(Mp) per axis where the products cost O(Mp Mc); the results agree with
the products to rounding. Arrays are in the 12-state layout of
:mod:`curvitrack.control.uav_model` (axis a at columns 3a .. 3a+2: position, velocity,
acceleration) unless named otherwise; SI units. These functions call only each other (the
cache rule of :mod:`curvitrack.compiled`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from curvitrack.compiled import compiled

# The 12-state layout (uav_model.UavState; tests/test_mpc.py checks that they agree): numba
# freezes module constants into the cached machine code, so they are written here.
_ORDER = 3  # position, velocity, acceleration per axis (uav_model.AXIS_ORDER)
_Z_VELOCITY = 7  # UavState.VZ
_HEADING = 9  # UavState.HEADING


@compiled
def rollout(
    d: NDArray[np.float64],
    e: NDArray[np.float64],
    state: NDArray[np.float64],
    inputs: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """States x_1 .. x_Mp into ``out`` (Mp, 12) from ``state`` x_0 (12,) under the jerks
    ``inputs`` (Mc, 4) [m/s^3, rad/s^3], the last held after Mc; ``d`` (3, 3), ``e`` (3,) are
    one axis' D', E'."""
    n_steps, n_inputs = out.shape[0], inputs.shape[0]
    for axis in range(inputs.shape[1]):
        column = _ORDER * axis
        p, v, a = state[column], state[column + 1], state[column + 2]
        for m in range(n_steps):
            u = inputs[min(m, n_inputs - 1), axis]
            p, v, a = (
                d[0, 0] * p + d[0, 1] * v + d[0, 2] * a + e[0] * u,
                d[1, 0] * p + d[1, 1] * v + d[1, 2] * a + e[1] * u,
                d[2, 0] * p + d[2, 1] * v + d[2, 2] * a + e[2] * u,
            )
            out[m, column], out[m, column + 1], out[m, column + 2] = p, v, a


@compiled
def rollout_adjoint(
    d: NDArray[np.float64],
    e: NDArray[np.float64],
    weights: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """``out`` (4, Mc) = the gradient of ``sum_m weights[m] . x_{m+1}`` (``weights`` (Mp, 12))
    with respect to the jerks u_0 .. u_{Mc-1} of :func:`rollout` (``Gamma' y`` per axis)."""
    n_steps, n_inputs = weights.shape[0], out.shape[1]
    for axis in range(out.shape[0]):
        column = _ORDER * axis
        for k in range(n_inputs):
            out[axis, k] = 0.0
        lp = lv = la = 0.0  # lambda_{m+1}
        for m in range(n_steps - 1, -1, -1):
            lp, lv, la = (
                weights[m, column] + d[0, 0] * lp + d[1, 0] * lv + d[2, 0] * la,
                weights[m, column + 1] + d[0, 1] * lp + d[1, 1] * lv + d[2, 1] * la,
                weights[m, column + 2] + d[0, 2] * lp + d[1, 2] * lv + d[2, 2] * la,
            )
            out[axis, min(m, n_inputs - 1)] += e[0] * lp + e[1] * lv + e[2] * la


@compiled
def row_bounds(
    frees: NDArray[np.float64],
    speed: NDArray[np.float64],
    acceleration: NDArray[np.float64],
    response: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """The hard QPs' row bounds ``-limit - free <= G U <= limit - free`` into ``out``
    (lower | upper, axis, speed | acceleration, step) for the free response ``frees`` (Mp, 12)
    and the per-axis bounds ``speed``, ``acceleration`` (4,).

    The rows bound the vehicle's *command* (docs/mpc.md, "The vehicle's response"): for an axis
    whose velocity follows its command c through a first-order lag of ``response`` [s], c =
    v + response a and dc/dt = a + response j; the free response has no jerk, so its command
    rate is its acceleration. With a zero response time the rows are the speed and acceleration.
    """
    for axis in range(out.shape[1]):
        column = _ORDER * axis
        lag = response[axis]
        for m in range(frees.shape[0]):
            free_v, free_a = frees[m, column + 1], frees[m, column + 2]
            free_c = free_v + lag * free_a
            out[0, axis, 0, m] = -speed[axis] - free_c
            out[1, axis, 0, m] = speed[axis] - free_c
            out[0, axis, 1, m] = -acceleration[axis] - free_a
            out[1, axis, 1, m] = acceleration[axis] - free_a


@compiled
def qp_terms(
    d: NDArray[np.float64],
    e: NDArray[np.float64],
    state: NDArray[np.float64],
    reference: NDArray[np.float64],
    headings: NDArray[np.float64],
    state_weights: NDArray[np.float64],
    landing_weights: NDArray[np.float64],
    deck_vz: NDArray[np.float64],
    change_weights: NDArray[np.float64],
    previous_input: NDArray[np.float64],
    speed: NDArray[np.float64],
    acceleration: NDArray[np.float64],
    response: NDArray[np.float64],
    frees: NDArray[np.float64],
    residual: NDArray[np.float64],
    linear: NDArray[np.float64],
    bounds: NDArray[np.float64],
) -> None:
    """The axis QPs' linear terms and row bounds for one solve (paper eq. 8-10).

    With the free response ``x_free`` (written to ``frees`` (Mp, 12)) from ``state`` (12,), the
    reference rows ``reference`` (Mp, 12) whose heading column is replaced by the unwrapped
    ``headings`` (Mp,) [rad], S = diag(``state_weights`` (12,)), J2's ``landing_weights`` =
    2 alpha_L f (Mp,) on the z velocity towards ``deck_vz`` (Mp,) [m/s], and T =
    diag(``change_weights`` (4,)) from u_{-1} = ``previous_input`` (4,):

        f = Gamma' y - 2 T u_{-1} e_0,
        y_m = 2 S (x_free,m - r_m) + w_m (vz_free,m - vz_deck,m) e_vz

    into ``linear`` (4, Mc) (``residual`` (Mp, 12) holds y); the row bounds go to ``bounds`` as
    :func:`row_bounds` writes them for the response times ``response`` (4,) [s].
    """
    rollout(d, e, state, np.zeros((1, linear.shape[0])), frees)
    for m in range(frees.shape[0]):
        for column in range(frees.shape[1]):
            target = headings[m] if column == _HEADING else reference[m, column]
            residual[m, column] = 2.0 * state_weights[column] * (frees[m, column] - target)
        residual[m, _Z_VELOCITY] += landing_weights[m] * (frees[m, _Z_VELOCITY] - deck_vz[m])
    rollout_adjoint(d, e, residual, linear)
    for axis in range(linear.shape[0]):
        linear[axis, 0] -= 2.0 * change_weights[axis] * previous_input[axis]
    row_bounds(frees, speed, acceleration, response, bounds)


@compiled
def plan_violation(
    states: NDArray[np.float64],
    inputs: NDArray[np.float64],
    speed: NDArray[np.float64],
    acceleration: NDArray[np.float64],
    jerk: NDArray[np.float64],
    response: NDArray[np.float64],
) -> float:
    """Largest excess of a predicted command or command rate (``states`` (Mp, 12): c = v +
    response a and a + response j per axis, :func:`row_bounds`; the speed and acceleration for
    a zero response time) or a jerk (``inputs`` (Mc, 4)) over its per-axis bound (negative when
    all are within); NaN when any entry of the plan is not finite."""
    worst = -math.inf
    n_inputs = inputs.shape[0]
    for m in range(states.shape[0]):
        for axis in range(inputs.shape[1]):
            column = _ORDER * axis
            if not math.isfinite(states[m, column]):
                return math.nan
            lag = response[axis]
            v, a = states[m, column + 1], states[m, column + 2]
            next_jerk = inputs[min(m + 1, n_inputs - 1), axis]
            for value, bound in (
                (v + lag * a, speed[axis]),
                (a + lag * next_jerk, acceleration[axis]),
            ):
                worst = _worse_excess(worst, abs(value) - bound)
                if math.isnan(worst):
                    return math.nan
    for k in range(n_inputs):
        for axis in range(inputs.shape[1]):
            worst = _worse_excess(worst, abs(inputs[k, axis]) - jerk[axis])
            if math.isnan(worst):
                return math.nan
    return worst


@compiled
def _worse_excess(worst: float, excess: float) -> float:
    """The larger of the largest excess so far ``worst`` and a new one ``excess`` (an entry's
    magnitude minus its bound, in the entry's unit), or NaN when ``excess`` is not finite and
    not below ``worst`` (:func:`plan_violation`)."""
    if not excess <= worst:
        if math.isnan(excess) or math.isinf(excess):
            return math.nan
        return excess
    return worst


@compiled
def roll_plan(
    d: NDArray[np.float64],
    e: NDArray[np.float64],
    state: NDArray[np.float64],
    inputs: NDArray[np.float64],
    speed: NDArray[np.float64],
    acceleration: NDArray[np.float64],
    jerk: NDArray[np.float64],
    response: NDArray[np.float64],
    out: NDArray[np.float64],
) -> float:
    """:func:`rollout` of the plan's jerks into ``out`` (Mp, 12), then its
    :func:`plan_violation`."""
    rollout(d, e, state, inputs, out)
    return plan_violation(out, inputs, speed, acceleration, jerk, response)
