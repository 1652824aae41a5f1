"""Fossen 3-DOF manoeuvring model of a twin-thruster surface vessel (surge, sway, yaw).

Equation of motion (Fossen 2021, Handbook of Marine Craft Hydrodynamics, eq. 6.111 restricted to
3 DOF with the centre of gravity at the body origin)::

    M nu_dot + C_RB(nu) nu + C_A(nu) nu + D(nu) nu = tau,    nu = [u, v, r]

with M = diag(m + a11, m + a22, Izz + a66) (a11 = -Xudot, a22 = -Yvdot, a66 = -Nrdot), damping
D(nu) nu = [Xu u + Xuu|u|u, Yv v + Yvv|v|v, Nr r + Nrr|r|r] (magnitudes), and written out::

    (m + a11) u_dot =  X + (m + a22) v r - Xu u - Xuu |u| u
    (m + a22) v_dot =    - (m + a11) u r - Yv v - Yvv |v| v
    (Izz + a66) r_dot = N + N_s + (a11 - a22) u v - Nr r - Nrr |r| r    (Munk moment optional)

The added-mass parts of the Coriolis/centripetal terms (a22 v r, a11 u r and the Munk moment)
are dropped when ``apply_added_mass_coriolis`` is False, as VRX's Gazebo-11 plugin does
(osrf/vrx#441); the rigid-body parts (m v r, m u r) always act, as Gazebo's physics integrates
them. Thrust: tau = [Fl + Fr, 0, (Fr - Fl) b] with b the thrusters' lateral offset,
each force saturated to [-max_reverse, max_forward] and optionally lagging its command with a
first-order time constant; N_s is an optional rudder-like steering moment, saturated to
+-max_steering_moment and applied without lag (0 for the hulls without one). Kinematics in the
world frame (ENU, heading CCW from east)::

    x_dot = u cos(psi) - v sin(psi),  y_dot = u sin(psi) + v cos(psi),  psi_dot = r

Disturbances (:mod:`curvitrack.sim.disturbances`, all zero by default): a body-frame force and
moment (X_d, Y_d, N_d) of wind and waves is added to the three equations, and with a world-frame
current (cx, cy) the damping acts on the velocity relative to the water, u_r = u - u_c and
v_r = v - v_c (the current in body axes); the kinematics keep the velocity over ground. Both are
held over one step. With everything zero the arithmetic is that of the undisturbed model.

Integration: classic RK4, a compiled kernel (:mod:`curvitrack.compiled`; one 600 s run is
tens of thousands of steps). The fastest eigenvalue of the presets is below 15 1/s, far inside RK4's
stability limit 2.8 / dt for dt <= 0.05 s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from curvitrack.compiled import compiled, record_array
from curvitrack.errors import InputError
from curvitrack.sim.vessel_presets import VesselParams, steady_speed

#: no disturbance: body-frame force X, Y [N], moment N [N m], world-frame current cx, cy [m/s]
CALM: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)


class VesselState(NamedTuple):
    """State of the vessel (SI units).

    Attributes:
        x, y: position of the body origin (= deck centre) in the world frame ENU [m].
        heading: yaw [rad], CCW from +x, *continuous* (not wrapped) so that it integrates
            smoothly; wrap it with :func:`curvitrack.geometry.wrap_to_pi` for output.
        surge, sway: body-frame velocity u (forward), v (left) [m/s].
        yaw_rate: r [rad/s].
        thrust_left, thrust_right: applied thruster forces [N] (the lag states).
    """

    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    surge: float = 0.0
    sway: float = 0.0
    yaw_rate: float = 0.0
    thrust_left: float = 0.0
    thrust_right: float = 0.0


class VesselModel:
    """The 3-DOF model of one vessel; see the module docstring for the equations."""

    def __init__(self, params: VesselParams) -> None:
        self.params = params
        p = params
        self._m11 = p.mass + p.added_mass_surge
        self._m22 = p.mass + p.added_mass_sway
        self._m66 = p.izz + p.added_mass_yaw
        added = 1.0 if p.apply_added_mass_coriolis else 0.0
        self._c_surge = p.mass + added * p.added_mass_sway  # coefficient of v r in surge
        self._c_sway = p.mass + added * p.added_mass_surge  # coefficient of -u r in sway
        munk = added if p.munk_moment else 0.0
        self._c_munk = munk * (p.added_mass_surge - p.added_mass_sway)
        self._lag = p.thruster_time_constant
        self._f_max = p.max_forward_thrust
        self._f_rev = p.max_reverse_thrust
        self._arm = p.thruster_lateral_offset
        self._n_steer = p.max_steering_moment
        self._coefficients = _Coefficients(
            self._m11, self._m22, self._m66, self._c_surge, self._c_sway, self._c_munk,
            p.surge_linear, p.surge_quadratic, p.sway_linear, p.sway_quadratic, p.yaw_linear,
            p.yaw_quadratic, self._arm, self._lag,
        )  # fmt: skip
        #: the same as a (1,) record: numba checks its type at a call faster than a tuple's
        self._record = record_array([self._coefficients], _COEFFICIENTS)

    def clip_thrust(self, left: float, right: float) -> tuple[float, float]:
        """Saturate two thrust commands [N] to [-max_reverse, max_forward]; reject NaN."""
        if not (left == left and right == right):  # NaN check without numpy
            raise InputError(f"thrust command must be finite, got ({left}, {right})")
        lo, hi = -self._f_rev, self._f_max
        return min(max(left, lo), hi), min(max(right, lo), hi)

    def clip_steering(self, moment: float) -> float:
        """Saturate a steering moment command [N m] to +-max_steering_moment; reject NaN."""
        if not moment == moment:
            raise InputError(f"steering moment command must be finite, got {moment}")
        return min(max(moment, -self._n_steer), self._n_steer)

    def _clip_command(self, command: Sequence[float]) -> tuple[float, float, float]:
        """(left, right[, steering]) command -> the three saturated actuator values."""
        left, right = self.clip_thrust(command[0], command[1])
        steering = self.clip_steering(command[2]) if len(command) > 2 else 0.0
        return left, right, steering

    def derivative(
        self,
        state: VesselState,
        command: Sequence[float],
        disturbance: Sequence[float] = CALM,
    ) -> VesselState:
        """Time derivative of ``state`` under the (unsaturated) command: thrusts (Fl, Fr) [N],
        optionally followed by the steering moment [N m]; ``disturbance`` as for :meth:`step`."""
        held = (*self._clip_command(command), *disturbance)
        return VesselState(*_rates(self._coefficients, tuple(state), held))

    def step(
        self,
        state: VesselState,
        command: Sequence[float],
        dt: float,
        disturbance: Sequence[float] = CALM,
    ) -> VesselState:
        """Advance ``state`` by ``dt`` [s] with RK4, the command held over the step.

        ``command`` is (Fl, Fr) [N] or (Fl, Fr, steering moment [N m]). Without a thruster lag
        the applied thrust equals the saturated command at the end of the step; with a lag it
        follows the command with the configured time constant. ``disturbance`` is (X, Y [N],
        N [N m] in the body frame, current cx, cy [m/s] in the world frame), held over the step.
        """
        if not dt > 0.0:
            raise InputError(f"dt must be > 0, got {dt}")
        held = (*self._clip_command(command), *disturbance)  # inputs held over the step
        return VesselState(*_rk4_step(self._record, tuple(state), held, dt))

    # --- analytic helpers -------------------------------------------------------------------

    def steady_surge_speed(self, total_thrust: float) -> float:
        """Straight-line steady surge speed [m/s] under a total forward thrust [N] (v = r = 0)."""
        if total_thrust < 0:
            raise InputError(
                f"total_thrust must be >= 0 for a forward steady speed, got {total_thrust}"
            )
        return steady_speed(total_thrust, self.params.surge_linear, self.params.surge_quadratic)

    def thrust_for_speed(self, speed: float) -> float:
        """Total thrust [N] holding surge ``speed`` [m/s] on a straight line (damping balance)."""
        return self.params.surge_drag(speed)

    def yaw_moment_for_rate(self, yaw_rate: float) -> float:
        """Yaw moment [N m] that holds a steady ``yaw_rate`` [rad/s] at v = 0 (damping balance)."""
        p = self.params
        return (p.yaw_linear + p.yaw_quadratic * abs(yaw_rate)) * yaw_rate

    def steady_sway(self, surge: float, yaw_rate: float) -> float:
        """Sway velocity [m/s] of a steady turn: Yv v + Yvv |v| v = -(m + a11) u r (sway balance).

        Negative (outward) for a left turn at forward speed.
        """
        p = self.params
        force = -self._c_sway * surge * yaw_rate
        return math.copysign(steady_speed(abs(force), p.sway_linear, p.sway_quadratic), force)

    def steady_turn_demand(self, surge: float, yaw_rate: float) -> tuple[float, float]:
        """Surge force X [N] and yaw moment N [N m] that hold a steady turn at ``surge`` [m/s]
        and ``yaw_rate`` [rad/s], with the steady sway of :meth:`steady_sway`:
        X = Xu u + Xuu |u| u - c_vr v r,  N = Nr r + Nrr |r| r - (a11 - a22) u v."""
        sway = self.steady_sway(surge, yaw_rate)
        surge_force = self.params.surge_drag(surge) - self._c_surge * sway * yaw_rate
        yaw_moment = self.yaw_moment_for_rate(yaw_rate) - self._c_munk * surge * sway
        return surge_force, yaw_moment

    def max_straight_speed(self) -> float:
        """Steady straight speed [m/s] at full forward thrust on both thrusters."""
        return self.params.max_straight_speed()

    def allocate(self, surge_force: float, yaw_moment: float) -> tuple[float, float]:
        """Left/right thrust [N] for a demanded surge force [N] and yaw moment [N m].

        Solves tau = [Fl + Fr, (Fr - Fl) b]; when saturated, the yaw moment has priority: the
        differential is limited first to what both thrusters can give, then the common part is
        limited so that neither thruster leaves [-max_reverse, max_forward].
        """
        half_range = 0.5 * (self._f_max + self._f_rev)
        diff = min(max(yaw_moment / (2.0 * self._arm), -half_range), half_range)
        common = 0.5 * surge_force
        common = min(max(common, -self._f_rev + abs(diff)), self._f_max - abs(diff))
        return common - diff, common + diff


class _Coefficients(NamedTuple):
    """The model's numbers in the equations of the module docstring (SI units): the inertias
    m11, m22, m66, the Coriolis coefficients, the damping terms, the thruster arm b [m] and the
    thruster lag [s] (0: none)."""

    m11: float
    m22: float
    m66: float
    c_surge: float
    c_sway: float
    c_munk: float
    xu: float
    xuu: float
    yv: float
    yvv: float
    nr: float
    nrr: float
    arm: float
    lag: float


@compiled
def _rates(
    k: _Coefficients, state: tuple[float, ...], held: tuple[float, ...]
) -> tuple[float, float, float, float, float, float, float, float]:
    """The 8 derivatives of ``state`` (x, y, psi, u, v, r, Fl, Fr) under the inputs ``held``:
    the two saturated thrust commands, the saturated steering moment and the disturbance (X, Y,
    N body frame, current cx, cy world frame)."""
    _, _, psi, u, v, r, fl, fr = state
    cmd_l, cmd_r, steer, fx, fy, fn, cx, cy = held
    if k.lag > 0.0:
        dfl = (cmd_l - fl) / k.lag
        dfr = (cmd_r - fr) / k.lag
    else:
        fl, fr, dfl, dfr = cmd_l, cmd_r, 0.0, 0.0
    c, s = math.cos(psi), math.sin(psi)
    if cx != 0.0 or cy != 0.0:  # damping on the velocity relative to the water
        ur, vr = u - (cx * c + cy * s), v - (cy * c - cx * s)
    else:
        ur, vr = u, v
    u_dot = (fl + fr + fx + k.c_surge * v * r - (k.xu + k.xuu * abs(ur)) * ur) / k.m11
    v_dot = (fy - k.c_sway * u * r - (k.yv + k.yvv * abs(vr)) * vr) / k.m22
    r_dot = (
        (fr - fl) * k.arm + steer + fn + k.c_munk * u * v - (k.nr + k.nrr * abs(r)) * r
    ) / k.m66
    return (u * c - v * s, u * s + v * c, r, u_dot, v_dot, r_dot, dfl, dfr)


#: the structured dtype of a :class:`_Coefficients` record
_COEFFICIENTS = np.dtype([(name, np.float64) for name in _Coefficients._fields])


@compiled
def _rk4_step(
    record: NDArray[np.void], state: tuple[float, ...], held: tuple[float, ...], dt: float
) -> tuple[float, float, float, float, float, float, float, float]:
    """Classic RK4 over ``dt`` [s] with the inputs ``held`` (as for :func:`_rates`) and the
    model's (1,) :class:`_Coefficients` record; without a thruster lag the applied thrust is the
    saturated command."""
    k = record[0]
    x, y, psi, u, v, r, fl, fr = state
    if k.lag <= 0.0:
        fl, fr = held[0], held[1]
    h = 0.5 * dt
    a1, b1, c1, d1, e1, g1, p1, q1 = _rates(k, (x, y, psi, u, v, r, fl, fr), held)
    a2, b2, c2, d2, e2, g2, p2, q2 = _rates(
        k, (x + h * a1, y + h * b1, psi + h * c1, u + h * d1, v + h * e1, r + h * g1,
            fl + h * p1, fr + h * q1), held,
    )  # fmt: skip
    a3, b3, c3, d3, e3, g3, p3, q3 = _rates(
        k, (x + h * a2, y + h * b2, psi + h * c2, u + h * d2, v + h * e2, r + h * g2,
            fl + h * p2, fr + h * q2), held,
    )  # fmt: skip
    a4, b4, c4, d4, e4, g4, p4, q4 = _rates(
        k, (x + dt * a3, y + dt * b3, psi + dt * c3, u + dt * d3, v + dt * e3, r + dt * g3,
            fl + dt * p3, fr + dt * q3), held,
    )  # fmt: skip
    w = dt / 6.0
    return (
        x + w * (a1 + 2.0 * (a2 + a3) + a4),
        y + w * (b1 + 2.0 * (b2 + b3) + b4),
        psi + w * (c1 + 2.0 * (c2 + c3) + c4),
        u + w * (d1 + 2.0 * (d2 + d3) + d4),
        v + w * (e1 + 2.0 * (e2 + e3) + e4),
        r + w * (g1 + 2.0 * (g2 + g3) + g4),
        fl + w * (p1 + 2.0 * (p2 + p3) + p4),
        fr + w * (q1 + 2.0 * (q2 + q3) + q4),
    )
