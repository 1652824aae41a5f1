"""The MRS-like inner loop of the simulated UAV (paper, Fig. 2, grey blocks).

Three stages, as in the MRS UAV System with a Pixhawk:

1. :class:`ReferenceTracker` (100 Hz): turns the MPC's velocity and heading-rate reference
   (world ENU, >= 20 Hz) into a smooth full-state reference chi = (position, velocity,
   acceleration, heading, heading rate) whose speed, acceleration and jerk respect one MRS
   constraint set (:class:`~curvitrack.control.constraints.ConstraintSet`; the horizontal limits
   bound the norm of the xy vectors, as MRS does). The velocity
   target is integrated into a position reference. With no reference for ``hover_timeout``
   (0.5 s) the target becomes zero: the UAV stops within the limits and holds position.
2. :class:`SE3Controller` (100 Hz): the geometric controller of Lee, Leok and McClamroch (2010),
   eq. 15-16: desired force F = m (Kp e_p + Kv e_v + a_ref + g e3) + integral, saturated so that
   altitude has priority over the horizontal force (vertical part first, then the horizontal part
   within the tilt and total-thrust limits); desired attitude R_d from F and the reference heading;
   outputs the collective thrust T_d = F . R e3 and body-rate commands omega_d = -K_R e_R + ff.
3. :class:`RateController` (every plant step, "Pixhawk"): tau = J K_w (omega_d - omega) + omega x J
   omega, then the X mixer with saturation that keeps roll/pitch before yaw and shifts the
   collective to fit.

:class:`InnerLoop` chains them at their own rates; its :meth:`InnerLoop.update` is called every
plant step and returns the four rotor thrust commands [N].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.control.constraints import ConstraintSet, constraint_set
from curvitrack.errors import InputError
from curvitrack.geometry import wrap_to_pi
from curvitrack.sim.quadrotor import QuadrotorState
from curvitrack.sim.quadrotor_config import (
    ControllerConfig,
    QuadrotorConfig,
    TrackerConfig,
    UAVSimConfig,
)


@dataclass(frozen=True)
class FullStateReference:
    """The tracker's output chi (world ENU): position [m], velocity [m/s], acceleration [m/s^2],
    jerk [m/s^3] (3,) each; heading [rad], heading rate [rad/s], heading acceleration [rad/s^2]."""

    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    jerk: NDArray[np.float64]
    heading: float
    heading_rate: float
    heading_acceleration: float


def _clip(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def shape_jerk(
    velocity: Sequence[float],
    acceleration: Sequence[float],
    target: Sequence[float],
    max_acceleration: float,
    max_jerk: float,
    gain: float,
    braking_jerk_fraction: float,
) -> list[float]:
    """Jerk that steers (velocity, acceleration) of an n-D reference to a velocity target.

    The desired acceleration points at the velocity error e with magnitude
    min(a_max, sqrt(2 J_b |e|), gain / 4 |e|): the square-root branch lets the acceleration ramp
    to zero at the braking jerk J_b = braking_jerk_fraction * j_max exactly as the error closes
    (no overshoot), the linear branch makes the loop critically damped near the target. The jerk
    is gain * (a_des - a), clipped to norm j_max. With gain * dt <= 1 the acceleration stays in the
    ball of radius a_max (it moves towards a_des, which lies inside it).
    """
    error = [t - v for t, v in zip(target, velocity, strict=True)]
    error_norm = math.hypot(*error)
    scale = 0.0
    if error_norm > 0.0:
        magnitude = min(
            max_acceleration,
            math.sqrt(2.0 * braking_jerk_fraction * max_jerk * error_norm),
            0.25 * gain * error_norm,
        )
        scale = magnitude / error_norm
    jerk = [gain * (scale * e - a) for e, a in zip(error, acceleration, strict=True)]
    jerk_norm = math.hypot(*jerk)
    if jerk_norm > max_jerk:
        shrink = max_jerk / jerk_norm
        jerk = [shrink * j for j in jerk]
    return jerk


class ReferenceTracker:
    """Velocity + heading-rate reference -> smooth full-state reference within one constraint set.

    Horizontal limits act on the norm of the xy vectors, vertical and heading limits on |.|.
    Call :meth:`reset` with the UAV's state before the first :meth:`step`.
    """

    def __init__(self, config: TrackerConfig, limits: ConstraintSet) -> None:
        self.config = config
        self.limits = limits
        self._limits = tuple(
            (axis.speed, axis.acceleration, axis.jerk)
            for axis in (limits.horizontal, limits.vertical, limits.heading)
        )
        self._gain, self._braking = config.acceleration_gain, config.braking_jerk_fraction
        self._position = [0.0, 0.0, 0.0]
        self._velocity = [0.0, 0.0, 0.0]
        self._acceleration = [0.0, 0.0, 0.0]
        self._jerk = [0.0, 0.0, 0.0]
        self._heading = 0.0
        self._heading_rate = 0.0
        self._heading_acceleration = 0.0

    def reset(self, position: Sequence[float], velocity: Sequence[float], heading: float) -> None:
        """Start from the UAV's position, velocity (clipped to the speed limits) and heading."""
        lim = self.limits
        vx, vy, vz = (float(v) for v in velocity)
        speed = math.hypot(vx, vy)
        if speed > lim.horizontal.speed:
            vx, vy = vx * lim.horizontal.speed / speed, vy * lim.horizontal.speed / speed
        vz = _clip(vz, -lim.vertical.speed, lim.vertical.speed)
        self._position = [float(p) for p in position]
        self._velocity = [vx, vy, vz]
        self._acceleration = [0.0, 0.0, 0.0]
        self._jerk = [0.0, 0.0, 0.0]
        self._heading = float(wrap_to_pi(heading))
        self._heading_rate = 0.0
        self._heading_acceleration = 0.0

    def step(self, dt: float, velocity_target: Sequence[float], heading_rate_target: float) -> None:
        """Advance the reference by ``dt`` [s] towards the (world-frame) velocity target [m/s]
        and heading-rate target [rad/s]; targets beyond the speed limits are clipped first."""
        (h_speed, h_acc, h_jerk), (v_speed, v_acc, v_jerk), (r_speed, r_acc, r_jerk) = self._limits
        tx, ty, tz = velocity_target
        speed = math.hypot(tx, ty)
        if speed > h_speed:
            tx, ty = tx * h_speed / speed, ty * h_speed / speed
        tz = _clip(tz, -v_speed, v_speed)
        rate_target = _clip(heading_rate_target, -r_speed, r_speed)
        gain, braking = self._gain, self._braking
        v, a = self._velocity, self._acceleration
        jxy = shape_jerk(v[:2], a[:2], (tx, ty), h_acc, h_jerk, gain, braking)
        (jz,) = shape_jerk(v[2:], a[2:], (tz,), v_acc, v_jerk, gain, braking)
        (jh,) = shape_jerk(
            (self._heading_rate,),
            (self._heading_acceleration,),
            (rate_target,),
            r_acc,
            r_jerk,
            gain,
            braking,
        )
        jx, jy = jxy
        px, py, pz = self._position
        vx, vy, vz = v
        ax, ay, az = a
        dt2, dt3 = 0.5 * dt * dt, dt * dt * dt / 6.0
        self._position = [
            px + dt * vx + dt2 * ax + dt3 * jx,
            py + dt * vy + dt2 * ay + dt3 * jy,
            pz + dt * vz + dt2 * az + dt3 * jz,
        ]
        vx, vy, vz = vx + dt * ax + dt2 * jx, vy + dt * ay + dt2 * jy, vz + dt * az + dt2 * jz
        speed = math.hypot(vx, vy)
        if speed > h_speed:
            vx, vy = vx * h_speed / speed, vy * h_speed / speed
        vz = _clip(vz, -v_speed, v_speed)
        self._velocity = [vx, vy, vz]
        self._acceleration = [ax + dt * jx, ay + dt * jy, az + dt * jz]
        self._jerk = [jx, jy, jz]
        rate, rate_acc = self._heading_rate, self._heading_acceleration
        heading = self._heading + dt * rate + dt2 * rate_acc + dt3 * jh
        if not -math.pi <= heading < math.pi:
            heading = float(wrap_to_pi(heading))
        self._heading = heading
        rate += dt * rate_acc + dt2 * jh
        self._heading_rate = _clip(rate, -r_speed, r_speed)
        self._heading_acceleration = rate_acc + dt * jh

    def flat(self) -> tuple[list[float], list[float], list[float], list[float], float, float]:
        """(position, velocity, acceleration, jerk, heading, heading rate) as floats."""
        return (
            self._position,
            self._velocity,
            self._acceleration,
            self._jerk,
            self._heading,
            self._heading_rate,
        )

    @property
    def reference(self) -> FullStateReference:
        """The current full-state reference chi as arrays."""
        return FullStateReference(
            position=np.array(self._position),
            velocity=np.array(self._velocity),
            acceleration=np.array(self._acceleration),
            jerk=np.array(self._jerk),
            heading=self._heading,
            heading_rate=self._heading_rate,
            heading_acceleration=self._heading_acceleration,
        )


class SE3Controller:
    """Geometric position/attitude controller (Lee et al. 2010): thrust [N], body rates [rad/s]."""

    def __init__(self, config: ControllerConfig, quadrotor: QuadrotorConfig) -> None:
        self.config = config
        self._mass = quadrotor.mass
        self._gravity = quadrotor.gravity
        self._max_thrust = quadrotor.max_total_thrust
        self._min_thrust = quadrotor.min_total_thrust
        self._tan_tilt = math.tan(config.max_tilt)
        self._min_vertical_force = (
            config.min_vertical_thrust_fraction * quadrotor.mass * quadrotor.gravity
        )
        self.integral = [0.0, 0.0, 0.0]

    def reset(self) -> None:
        """Clear the integral terms."""
        self.integral = [0.0, 0.0, 0.0]

    def update(
        self,
        dt: float,
        reference: Sequence,
        position: Sequence[float],
        velocity: Sequence[float],
        rotation: Sequence[float],
    ) -> tuple[float, tuple[float, float, float]]:
        """One control step of ``dt`` [s]; ``rotation`` is R_wb row-major (9 floats).

        Returns (collective thrust [N], body-rate command (p, q, r) [rad/s]).
        """
        c = self.config
        ref_p, ref_v, ref_a, ref_j, ref_heading, ref_heading_rate = reference
        ex, ey, ez = ref_p[0] - position[0], ref_p[1] - position[1], ref_p[2] - position[2]
        evx, evy, evz = ref_v[0] - velocity[0], ref_v[1] - velocity[1], ref_v[2] - velocity[2]
        limit = c.integral_limit
        ix, iy, iz = self.integral
        ix = _clip(ix + c.ki_xy * ex * dt, -limit, limit)
        iy = _clip(iy + c.ki_xy * ey * dt, -limit, limit)
        iz = _clip(iz + c.ki_z * ez * dt, -limit, limit)
        self.integral = [ix, iy, iz]
        m = self._mass
        fx = m * (c.kp_xy * ex + c.kv_xy * evx + ref_a[0] + ix)
        fy = m * (c.kp_xy * ey + c.kv_xy * evy + ref_a[1] + iy)
        fz = m * (c.kp_z * ez + c.kv_z * evz + ref_a[2] + iz + self._gravity)

        # Saturation, altitude first: vertical force within limits, then the horizontal force
        # within the tilt limit and the thrust left over.
        fz = _clip(fz, self._min_vertical_force, self._max_thrust)
        horizontal = math.hypot(fx, fy)
        horizontal_max = min(
            fz * self._tan_tilt, math.sqrt(max(0.0, self._max_thrust**2 - fz * fz))
        )
        saturated = horizontal > horizontal_max
        if saturated:
            fx, fy = fx * horizontal_max / horizontal, fy * horizontal_max / horizontal
        f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        b3x, b3y, b3z = fx / f_norm, fy / f_norm, fz / f_norm

        # Desired attitude R_d = [b1 b2 b3]: b3 along F, b1 closest to the reference heading.
        ch, sh = math.cos(ref_heading), math.sin(ref_heading)
        b2x, b2y, b2z = -b3z * sh, b3z * ch, b3x * sh - b3y * ch  # b3 x (cos, sin, 0)
        n2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
        b2x, b2y, b2z = b2x / n2, b2y / n2, b2z / n2
        b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x

        # e_R = vee(R_d^T R - R^T R_d) / 2; M = R_d^T R, M_ij = b_i . (column j of R).
        r = rotation
        m01 = b1x * r[1] + b1y * r[4] + b1z * r[7]
        m02 = b1x * r[2] + b1y * r[5] + b1z * r[8]
        m10 = b2x * r[0] + b2y * r[3] + b2z * r[6]
        m12 = b2x * r[2] + b2y * r[5] + b2z * r[8]
        m20 = b3x * r[0] + b3y * r[3] + b3z * r[6]
        m21 = b3x * r[1] + b3y * r[4] + b3z * r[7]
        erx, ery, erz = 0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)
        thrust = _clip(fx * r[2] + fy * r[5] + fz * r[8], self._min_thrust, self._max_thrust)

        # Feed-forward: the tilt rate that the reference jerk asks for (db3/dt = m j_perp / |F|,
        # omega_x = -b2 . db3/dt, omega_y = b1 . db3/dt), unless the force is saturated, and the
        # heading rate as a world-z rate in the body frame (R^T e3).
        ffx = ffy = 0.0
        if not saturated:
            jx, jy, jz = m * ref_j[0] / f_norm, m * ref_j[1] / f_norm, m * ref_j[2] / f_norm
            ffx = -(b2x * jx + b2y * jy + b2z * jz)
            ffy = b1x * jx + b1y * jy + b1z * jz
        max_xy, max_z = c.max_body_rate_xy, c.max_body_rate_z
        wx = -c.kr_xy * erx + ffx + ref_heading_rate * r[6]
        wy = -c.kr_xy * ery + ffy + ref_heading_rate * r[7]
        wz = -c.kr_z * erz + ref_heading_rate * r[8]
        rates = (_clip(wx, -max_xy, max_xy), _clip(wy, -max_xy, max_xy), _clip(wz, -max_z, max_z))
        return thrust, rates


class RateController:
    """Attitude-rate loop and X mixer: (thrust, body-rate command) -> rotor thrust commands [N]."""

    def __init__(self, config: ControllerConfig, quadrotor: QuadrotorConfig) -> None:
        self._gains = (config.rate_gain_xy, config.rate_gain_xy, config.rate_gain_z)
        self._inertia = (quadrotor.inertia_xx, quadrotor.inertia_yy, quadrotor.inertia_zz)
        self._lever = quadrotor.arm_length / math.sqrt(2.0)
        self._yaw_coefficient = quadrotor.yaw_moment_coefficient
        self._bounds = (quadrotor.min_motor_thrust, quadrotor.max_motor_thrust)

    def update(
        self, thrust: float, rate_command: Sequence[float], body_rates: Sequence[float]
    ) -> tuple[float, float, float, float]:
        """Rotor thrusts [N] that give ``thrust`` and the torque tracking ``rate_command``.

        When the rotors saturate, roll/pitch torque is kept before yaw torque and the collective
        is shifted (then the roll/pitch torque scaled) to fit the rotor limits.
        """
        kx, ky, kz = self._gains
        jx, jy, jz = self._inertia
        p, q, r = body_rates
        tau_x = jx * kx * (rate_command[0] - p) + (jz - jy) * q * r
        tau_y = jy * ky * (rate_command[1] - q) + (jx - jz) * r * p
        tau_z = jz * kz * (rate_command[2] - r) + (jy - jx) * p * q
        cx, cy = tau_x / (4.0 * self._lever), tau_y / (4.0 * self._lever)
        cz = tau_z / (4.0 * self._yaw_coefficient)
        u1, u2, u3, u4 = cx - cy, cx + cy, -cx + cy, -cx - cy
        lo, hi = self._bounds
        u_min, u_max = min(u1, u2, u3, u4), max(u1, u2, u3, u4)
        if u_max - u_min > hi - lo:
            shrink = (hi - lo) / (u_max - u_min)
            u1, u2, u3, u4 = u1 * shrink, u2 * shrink, u3 * shrink, u4 * shrink
            u_min, u_max = u_min * shrink, u_max * shrink
        base = 0.25 * thrust
        if base > hi - u_max:
            base = hi - u_max
        if base < lo - u_min:
            base = lo - u_min
        f1, f2, f3, f4 = base + u1, base + u2, base + u3, base + u4
        # Rotors 1 and 3 take +cz, 2 and 4 take -cz: the largest yaw share that fits.
        if cz > 0.0:
            room = min(hi - f1, hi - f3, f2 - lo, f4 - lo)
        else:
            room = min(f1 - lo, f3 - lo, hi - f2, hi - f4)
        magnitude = abs(cz)
        if magnitude > room:
            cz = math.copysign(max(room, 0.0), cz)
        return f1 + cz, f2 - cz, f3 + cz, f4 - cz


def _finite(name: str, value: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.isfinite(array).all():
        bad = np.flatnonzero(~np.isfinite(array))
        raise InputError(f"{name}[{bad[0]}] must be finite, got {array.ravel()[bad[0]]}")
    return array


class InnerLoop:
    """Reference tracker -> SE(3) controller (both at ``controller.rate``) -> rate loop and mixer.

    Args:
        config: the UAV's configs (the controller's model of the vehicle is ``config.quadrotor``).
        limits: the constraint set the reference respects (default: MRS "fast").
    """

    def __init__(
        self, config: UAVSimConfig | None = None, limits: ConstraintSet | None = None
    ) -> None:
        self.config = config or UAVSimConfig()
        self.limits = limits or constraint_set("fast")
        self.tracker = ReferenceTracker(self.config.tracker, self.limits)
        self.controller = SE3Controller(self.config.controller, self.config.quadrotor)
        self.rate_controller = RateController(self.config.controller, self.config.quadrotor)
        self._period = 1.0 / self.config.controller.rate
        self._next_control = -math.inf
        self._last_control: float | None = None
        self._reference_time: float | None = None
        self._velocity_target = (0.0, 0.0, 0.0)
        self._heading_rate_target = 0.0
        self._thrust = 0.0
        self._rate_command = (0.0, 0.0, 0.0)
        self._started = False

    def set_reference(self, t: float, velocity: ArrayLike, heading_rate: float) -> None:
        """The MPC's reference at time ``t`` [s]: world-frame velocity [m/s] (3,) and heading
        rate [rad/s]. It is held until the next one; after ``hover_timeout`` without one the UAV
        hovers."""
        time = float(_finite("t", [t], (1,))[0])
        if self._reference_time is not None and time < self._reference_time:
            raise InputError(
                f"reference time {time} s is before the previous one {self._reference_time} s"
            )
        self._velocity_target = tuple(_finite("velocity", velocity, (3,)).tolist())
        self._heading_rate_target = float(_finite("heading_rate", [heading_rate], (1,))[0])
        self._reference_time = time

    def hovering(self, t: float) -> bool:
        """Whether the tracker hovers at ``t`` [s]: no reference yet, or none for the timeout."""
        return (
            self._reference_time is None
            or t - self._reference_time > self.config.tracker.hover_timeout
        )

    def update(self, t: float, state: QuadrotorState) -> tuple[float, float, float, float]:
        """Rotor thrust commands [N] for the plant at time ``t`` [s] from a state snapshot."""
        return self.update_flat(
            t,
            state.position.tolist(),
            state.velocity.tolist(),
            state.rotation.ravel().tolist(),
            state.body_rates.tolist(),
        )

    def update_flat(
        self,
        t: float,
        position: Sequence[float],
        velocity: Sequence[float],
        rotation: Sequence[float],
        body_rates: Sequence[float],
    ) -> tuple[float, float, float, float]:
        """:meth:`update` on floats: R_wb row-major (9,), the rest (3,) each (see
        :meth:`~curvitrack.sim.quadrotor.Quadrotor.flat_state`). Call it every plant step; the
        tracker and SE(3) controller run when their period has elapsed."""
        if not self._started:
            self.tracker.reset(position, velocity, math.atan2(rotation[3], rotation[0]))
            self.controller.reset()
            self._started = True
        if t >= self._next_control - 1e-9:
            if self._last_control is None:
                dt = self._period
                self._next_control = t + self._period
            else:
                dt = max(t - self._last_control, 1e-6)
                hover = self.hovering(t)
                self.tracker.step(
                    dt,
                    (0.0, 0.0, 0.0) if hover else self._velocity_target,
                    0.0 if hover else self._heading_rate_target,
                )
                self._next_control += self._period
                if self._next_control <= t:
                    self._next_control = t + self._period
            self._thrust, self._rate_command = self.controller.update(
                dt, self.tracker.flat(), position, velocity, rotation
            )
            self._last_control = t
        return self.rate_controller.update(self._thrust, self._rate_command, body_rates)

    @property
    def reference(self) -> FullStateReference:
        """The tracker's current full-state reference."""
        return self.tracker.reference

    @property
    def rate_command(self) -> tuple[float, float, float]:
        """The SE(3) controller's last body-rate command [rad/s]."""
        return self._rate_command
