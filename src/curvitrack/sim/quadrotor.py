"""Rigid-body quadrotor plant with first-order motor lag (X configuration).

State (world frame ENU, body frame x forward / y left / z up):
position p [m], velocity v [m/s], attitude quaternion q = (w, x, y, z) rotating body vectors into
the world, body rates omega [rad/s] and the four rotor thrusts f_i [N].

Dynamics (Newton-Euler, Lee et al. 2010 eq. 2-5 plus drag and motor lag):

    f_i'  = (clip(f_cmd_i, f_min, f_max) - f_i) / tau_m            (first-order motor lag)
    m v'  = -m g e3 + R (sum f_i) e3 - R D R^T v                     (D = diag(d_xy, d_xy, d_z))
    J w'  = tau(f) - w x J w                                          (tau from the X mixer)
    q'    = q * (0, w) / 2

Integration is semi-implicit at the caller's step: the motor lag is discretised exactly
(exponential), then body rates, attitude (exact rotation of the step, renormalised), velocity and
position follow with the updated values. All arithmetic is on Python floats: this is the cost
that sets the closed-loop real-time factor (docs/quadrotor.md gives measured numbers).

Rotor layout (X, seen from above): rotor 1 front-left (+45 deg from body x), 2 rear-left (+135),
3 rear-right (-135), 4 front-right (-45); rotors 1 and 3 produce +yaw torque, 2 and 4 -yaw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.errors import InputError
from curvitrack.sim.quadrotor_config import QuadrotorConfig


@dataclass(frozen=True)
class QuadrotorState:
    """A snapshot of the plant's state (copies; changing them does not change the plant).

    Attributes:
        time: simulated time [s].
        position, velocity, acceleration: world frame ENU [m], [m/s], [m/s^2]; acceleration is
            the true linear acceleration of the last step (what an ideal IMU + estimator gives).
        rotation: R_wb (3 x 3), body-to-world.
        quaternion: (w, x, y, z) of R_wb.
        body_rates: angular velocity in the body frame [rad/s].
        motor_thrusts: the four rotor thrusts [N].
        heading: yaw about +z, CCW from +x, in [-pi, pi) [rad].
        heading_rate, heading_acceleration: time derivatives of the ZYX yaw [rad/s], [rad/s^2].
    """

    time: float
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    rotation: NDArray[np.float64]
    quaternion: NDArray[np.float64]
    body_rates: NDArray[np.float64]
    motor_thrusts: NDArray[np.float64]
    heading: float
    heading_rate: float
    heading_acceleration: float

    @property
    def thrust(self) -> float:
        """Collective thrust along body +z [N]."""
        return float(self.motor_thrusts.sum())

    @property
    def tilt(self) -> float:
        """Angle between body +z and world +z [rad]."""
        return math.acos(max(-1.0, min(1.0, float(self.rotation[2, 2]))))


def rotation_from_quaternion(w: float, x: float, y: float, z: float) -> tuple[float, ...]:
    """Row-major R_wb (9 floats) of a unit quaternion (w, x, y, z)."""
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return (
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    )


def yaw_rate_from_body_rates(rotation: Sequence[float], p: float, q: float, r: float) -> float:
    """ZYX yaw rate [rad/s]: (q sin(roll) + r cos(roll)) / cos(pitch), R given row-major."""
    roll = math.atan2(rotation[7], rotation[8])
    cos_pitch = math.hypot(rotation[7], rotation[8])
    return (q * math.sin(roll) + r * math.cos(roll)) / max(cos_pitch, 1e-6)


def _finite_vector(name: str, value: ArrayLike, size: int) -> list[float]:
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got {array.shape}")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] must be finite, got {array[bad[0]]}")
    return array.tolist()


class Quadrotor:
    """The simulated quadrotor: call :meth:`step` with rotor thrust commands.

    Args:
        config: physical parameters.
        position: initial position [m] (3,), world ENU.
        heading: initial heading [rad]; the vehicle starts level, rotors at hover thrust (so a
            hover controller starts without a transient).
        velocity: initial world velocity [m/s] (3,), at rest by default (a start in forward
            flight: level, so the drag decelerates it until the controller tilts).
    """

    def __init__(
        self,
        config: QuadrotorConfig | None = None,
        position: ArrayLike = (0.0, 0.0, 0.0),
        heading: float = 0.0,
        velocity: ArrayLike = (0.0, 0.0, 0.0),
    ) -> None:
        self.config = config or QuadrotorConfig()
        c = self.config
        self._mass = c.mass
        self._gravity = c.gravity
        self._inertia = (c.inertia_xx, c.inertia_yy, c.inertia_zz)
        self._lever = c.arm_length / math.sqrt(2.0)
        self._yaw_coefficient = c.yaw_moment_coefficient
        self._drag = (c.drag_xy, c.drag_xy, c.drag_z)
        self._thrust_bounds = (c.min_motor_thrust, c.max_motor_thrust)
        self._motor_time_constant = c.motor_time_constant
        self._blend_dt, self._blend = math.nan, math.nan  # the last dt and its motor blend
        hover = min(max(c.mass * c.gravity / 4.0, c.min_motor_thrust), c.max_motor_thrust)
        self.time = 0.0
        self._position = _finite_vector("position", position, 3)
        heading_value = _finite_vector("heading", [heading], 1)[0]
        self._velocity = _finite_vector("velocity", velocity, 3)
        self._acceleration = [0.0, 0.0, 0.0]
        self._quaternion = [math.cos(heading_value / 2.0), 0.0, 0.0, math.sin(heading_value / 2.0)]
        self._rotation = rotation_from_quaternion(*self._quaternion)
        self._rates = [0.0, 0.0, 0.0]
        self._motors = [hover] * 4
        self._heading_rate = 0.0
        self._heading_acceleration = 0.0

    # -- fast read access (floats) for the inner loop -------------------------------------------
    @property
    def state(self) -> QuadrotorState:
        """A snapshot of the current state as numpy arrays."""
        rotation = np.array(self._rotation).reshape(3, 3)
        heading = self.flat_kinematics()[3]
        return QuadrotorState(
            time=self.time,
            position=np.array(self._position),
            velocity=np.array(self._velocity),
            acceleration=np.array(self._acceleration),
            rotation=rotation,
            quaternion=np.array(self._quaternion),
            body_rates=np.array(self._rates),
            motor_thrusts=np.array(self._motors),
            heading=heading,
            heading_rate=self._heading_rate,
            heading_acceleration=self._heading_acceleration,
        )

    def flat_kinematics(
        self,
    ) -> tuple[list[float], list[float], list[float], float, float, float]:
        """(position, velocity, acceleration, heading, heading rate, heading acceleration) as
        floats: the MPC's state without building :attr:`state`'s arrays. The lists are the
        plant's own; do not modify them."""
        rot = self._rotation
        return (
            self._position,
            self._velocity,
            self._acceleration,
            math.atan2(rot[3], rot[0]),
            self._heading_rate,
            self._heading_acceleration,
        )

    def flat_state(self) -> tuple[list[float], list[float], tuple[float, ...], list[float], float]:
        """(position, velocity, R_wb row-major, body rates, collective thrust), as floats.

        The same numbers as :attr:`state` without building arrays: the inner loop reads this
        every plant step. The lists are the plant's own; do not modify them.
        """
        m = self._motors
        thrust = m[0] + m[1] + m[2] + m[3]
        return self._position, self._velocity, self._rotation, self._rates, thrust

    # -- dynamics -------------------------------------------------------------------------------
    def _motor_blend(self, dt: float) -> float:
        """The motors' first-order lag over ``dt`` [s], kept for the next step (dt rarely
        changes)."""
        self._blend_dt = dt
        self._blend = 1.0 - math.exp(-dt / self._motor_time_constant)
        return self._blend

    def step(self, dt: float, motor_commands: Sequence[float]) -> None:
        """Advance the plant by ``dt`` [s] with rotor thrust commands [N] (4,), clipped to limits.

        Raises:
            InputError: if ``dt`` is not positive and finite or a command is not finite.
        """
        if not (dt > 0.0 and math.isfinite(dt)):
            raise InputError(f"dt must be positive and finite, got {dt}")
        if len(motor_commands) != 4:
            raise InputError(f"motor_commands must have 4 entries, got {len(motor_commands)}")
        c1, c2, c3, c4 = motor_commands
        c1, c2, c3, c4 = float(c1), float(c2), float(c3), float(c4)
        if not (
            math.isfinite(c1) and math.isfinite(c2) and math.isfinite(c3) and math.isfinite(c4)
        ):
            i = next(i for i, c in enumerate((c1, c2, c3, c4)) if not math.isfinite(c))
            raise InputError(f"motor_commands[{i}] must be finite, got {motor_commands[i]}")
        lo, hi = self._thrust_bounds
        blend = self._blend if dt == self._blend_dt else self._motor_blend(dt)
        m1, m2, m3, m4 = self._motors
        f1 = m1 + blend * ((lo if c1 < lo else hi if c1 > hi else c1) - m1)
        f2 = m2 + blend * ((lo if c2 < lo else hi if c2 > hi else c2) - m2)
        f3 = m3 + blend * ((lo if c3 < lo else hi if c3 > hi else c3) - m3)
        f4 = m4 + blend * ((lo if c4 < lo else hi if c4 > hi else c4) - m4)
        self._motors = [f1, f2, f3, f4]
        thrust = f1 + f2 + f3 + f4
        lever, kq = self._lever, self._yaw_coefficient
        tau_x = lever * (f1 + f2 - f3 - f4)
        tau_y = lever * (-f1 + f2 + f3 - f4)
        tau_z = kq * (f1 - f2 + f3 - f4)

        # Euler's equation, body frame.
        jx, jy, jz = self._inertia
        p, q, r = self._rates
        p_new = p + dt * (tau_x - (jz - jy) * q * r) / jx
        q_new = q + dt * (tau_y - (jx - jz) * r * p) / jy
        r_new = r + dt * (tau_z - (jy - jx) * p * q) / jz
        self._rates = [p_new, q_new, r_new]

        # Attitude: q <- q * exp(omega dt / 2), exact for constant omega over the step.
        w0, x0, y0, z0 = self._quaternion
        norm = math.sqrt(p_new * p_new + q_new * q_new + r_new * r_new)
        half = 0.5 * norm * dt
        if norm > 1e-12:
            s = math.sin(half) / norm
            dw, dx, dy, dz = math.cos(half), p_new * s, q_new * s, r_new * s
        else:
            dw, dx, dy, dz = 1.0, 0.5 * dt * p_new, 0.5 * dt * q_new, 0.5 * dt * r_new
        w = w0 * dw - x0 * dx - y0 * dy - z0 * dz
        x = w0 * dx + x0 * dw + y0 * dz - z0 * dy
        y = w0 * dy - x0 * dz + y0 * dw + z0 * dx
        z = w0 * dz + x0 * dy - y0 * dx + z0 * dw
        inv = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
        self._quaternion = [w * inv, x * inv, y * inv, z * inv]
        rot = rotation_from_quaternion(*self._quaternion)
        self._rotation = rot

        # Translation: thrust along body z, linear drag in the body frame, gravity.
        vx, vy, vz = self._velocity
        bx = rot[0] * vx + rot[3] * vy + rot[6] * vz
        by = rot[1] * vx + rot[4] * vy + rot[7] * vz
        bz = rot[2] * vx + rot[5] * vy + rot[8] * vz
        dxy, _, dzz = self._drag
        fbx, fby, fbz = -dxy * bx, -dxy * by, thrust - dzz * bz
        inv_m = 1.0 / self._mass
        ax = (rot[0] * fbx + rot[1] * fby + rot[2] * fbz) * inv_m
        ay = (rot[3] * fbx + rot[4] * fby + rot[5] * fbz) * inv_m
        az = (rot[6] * fbx + rot[7] * fby + rot[8] * fbz) * inv_m - self._gravity
        self._acceleration = [ax, ay, az]
        vx, vy, vz = vx + dt * ax, vy + dt * ay, vz + dt * az
        self._velocity = [vx, vy, vz]
        pos = self._position
        self._position = [pos[0] + dt * vx, pos[1] + dt * vy, pos[2] + dt * vz]

        heading_rate = yaw_rate_from_body_rates(rot, p_new, q_new, r_new)
        self._heading_acceleration = (heading_rate - self._heading_rate) / dt
        self._heading_rate = heading_rate
        self.time += dt

    # -- contact hook ---------------------------------------------------------------------------
    def rest_on(self, surface_z: float, surface_velocity: ArrayLike = (0.0, 0.0, 0.0)) -> bool:
        """Contact with a horizontal surface at ``surface_z`` [m] moving at ``surface_velocity``.

        If the UAV's origin is at or below the surface, it is placed on it and moves with it
        (velocity set to the surface's, body rates zeroed, acceleration set to zero); the closed
        loop calls this after each step while the UAV is over the deck or the ground. Returns
        whether contact happened.
        """
        height = _finite_vector("surface_z", [surface_z], 1)[0]
        if self._position[2] > height:
            return False
        self._position[2] = height
        self._velocity = _finite_vector("surface_velocity", surface_velocity, 3)
        self._rates = [0.0, 0.0, 0.0]
        self._acceleration = [0.0, 0.0, 0.0]
        self._heading_rate = 0.0
        self._heading_acceleration = 0.0
        return True
