"""The simulated UAV's per-step arithmetic, compiled (:mod:`curvitrack.compiled`).

The plant (:class:`~curvitrack.sim.quadrotor.Quadrotor`: rigid body, motor lag) and the MRS-like
inner loop (:class:`~curvitrack.sim.inner_loop.InnerLoop`: reference tracker, SE(3) controller,
rate loop and mixer) step 200 times per simulated second; here are their equations as kernels
on float64 state arrays (the ``STATE_*``, ``TRACKER_*`` and ``LOOP_*`` offsets) and parameter
tuples built once from the configs, and :func:`advance_uav`, the loop that chains them between
two MPC ticks. The PX4-style velocity loop of :mod:`curvitrack.sim.px4_velocity` flies the same
plant with the SE(3) controller's attitude stage (:func:`attitude_control`), the rate loop and
mixer (:func:`px4_update`, :func:`advance_px4`; ``LOOP_*`` + ``PX4_*`` offsets). The classes of
those modules are the checked Python interface to the same arrays; their docstrings give the
models and their sources.

All kernels that call each other live in this one module: numba's on-disk cache is checked
against the source file of the function it compiled, not against the files of the functions it
calls (docs/simulator.md, "Speed").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from curvitrack.compiled import compiled, record_array
from curvitrack.control.constraints import ConstraintSet
from curvitrack.sim.quadrotor_config import ControllerConfig, QuadrotorConfig, TrackerConfig
from curvitrack.sim.vehicle_config import Px4VelocityConfig

# Offsets into the plant's state array (float64).
STATE_POSITION = 0  # (3,) [m] world ENU
STATE_VELOCITY = 3  # (3,) [m/s]
STATE_ACCELERATION = 6  # (3,) [m/s^2] the last step's linear acceleration
STATE_QUATERNION = 9  # (4,) (w, x, y, z) of R_wb
STATE_ROTATION = 13  # (9,) R_wb row-major (from the quaternion)
STATE_BODY_RATES = 22  # (3,) [rad/s]
STATE_MOTORS = 25  # (4,) rotor thrusts [N]
STATE_HEADING_RATE = 29  # ZYX yaw rate [rad/s]
STATE_HEADING_ACCELERATION = 30  # [rad/s^2], the last step's difference
STATE_TIME = 31  # simulated time [s]
STATE_SIZE = 32


class PlantParameters(NamedTuple):
    """The numbers :func:`plant_step` needs, from :class:`QuadrotorConfig` (SI units)."""

    mass: float
    gravity: float
    inertia_xx: float
    inertia_yy: float
    inertia_zz: float
    lever: float  # [m] rotor to body x / y axis: arm_length / sqrt(2)
    yaw_moment_coefficient: float
    drag_xy: float
    drag_z: float
    min_motor_thrust: float
    max_motor_thrust: float
    motor_time_constant: float

    @classmethod
    def of(cls, c: QuadrotorConfig) -> PlantParameters:
        return cls(
            c.mass, c.gravity, c.inertia_xx, c.inertia_yy, c.inertia_zz,
            c.arm_length / math.sqrt(2.0), c.yaw_moment_coefficient, c.drag_xy, c.drag_z,
            c.min_motor_thrust, c.max_motor_thrust, c.motor_time_constant,
        )  # fmt: skip


# Offsets into the tracker's state array (float64), world ENU.
TRACKER_POSITION = 0  # (3,) [m]
TRACKER_VELOCITY = 3  # (3,) [m/s]
TRACKER_ACCELERATION = 6  # (3,) [m/s^2]
TRACKER_JERK = 9  # (3,) [m/s^3]
TRACKER_HEADING = 12  # [rad] in [-pi, pi)
TRACKER_HEADING_RATE = 13  # [rad/s]
TRACKER_HEADING_ACCELERATION = 14  # [rad/s^2]
TRACKER_SIZE = 15

# Offsets into the inner loop's own state array (float64); NaN times mean "not yet".
LOOP_NEXT_CONTROL = 0  # [s] when the tracker and the SE(3) controller run next
LOOP_LAST_CONTROL = 1  # [s] when they ran last
LOOP_REFERENCE_TIME = 2  # [s] of the MPC's latest reference
LOOP_TARGET_VELOCITY = 3  # (3,) [m/s] the MPC's velocity reference
LOOP_TARGET_HEADING_RATE = 6  # [rad/s]
LOOP_THRUST = 7  # [N] the SE(3) controller's last collective thrust
LOOP_RATE_COMMAND = 8  # (3,) [rad/s] its last body-rate command
LOOP_STARTED = 11  # 1.0 once the tracker started from the UAV's state
LOOP_INTEGRAL = 12  # (3,) [m/s^2] the controller's integral accelerations
LOOP_SIZE = 15

_TWO_PI = 2.0 * math.pi


class TrackerParameters(NamedTuple):
    """One MRS constraint set (speed [m/s or rad/s], acceleration, jerk per axis group) and
    the tracker's shaping gains (:class:`TrackerConfig`)."""

    horizontal_speed: float
    horizontal_acceleration: float
    horizontal_jerk: float
    vertical_speed: float
    vertical_acceleration: float
    vertical_jerk: float
    heading_speed: float
    heading_acceleration: float
    heading_jerk: float
    acceleration_gain: float
    braking_jerk_fraction: float

    @classmethod
    def of(cls, config: TrackerConfig, limits: ConstraintSet) -> TrackerParameters:
        h, v, r = limits.horizontal, limits.vertical, limits.heading
        return cls(
            h.speed, h.acceleration, h.jerk, v.speed, v.acceleration, v.jerk,
            r.speed, r.acceleration, r.jerk, config.acceleration_gain,
            config.braking_jerk_fraction,
        )  # fmt: skip


class ControllerParameters(NamedTuple):
    """The SE(3) controller's gains and limits (:class:`ControllerConfig`) and its model of the
    vehicle (:class:`QuadrotorConfig`)."""

    mass: float
    gravity: float
    max_thrust: float
    min_thrust: float
    tan_tilt: float
    min_vertical_force: float
    kp_xy: float
    kv_xy: float
    kp_z: float
    kv_z: float
    ki_xy: float
    ki_z: float
    integral_limit: float
    kr_xy: float
    kr_z: float
    max_body_rate_xy: float
    max_body_rate_z: float

    @classmethod
    def of(cls, c: ControllerConfig, q: QuadrotorConfig) -> ControllerParameters:
        return cls(
            q.mass, q.gravity, q.max_total_thrust, q.min_total_thrust, math.tan(c.max_tilt),
            c.min_vertical_thrust_fraction * q.mass * q.gravity, c.kp_xy, c.kv_xy, c.kp_z,
            c.kv_z, c.ki_xy, c.ki_z, c.integral_limit, c.kr_xy, c.kr_z, c.max_body_rate_xy,
            c.max_body_rate_z,
        )  # fmt: skip


class MixerParameters(NamedTuple):
    """The rate loop's gains [1/s] and the X mixer's model of the vehicle."""

    gain_xy: float
    gain_z: float
    inertia_xx: float
    inertia_yy: float
    inertia_zz: float
    lever: float  # [m] arm_length / sqrt(2)
    yaw_moment_coefficient: float
    min_motor_thrust: float
    max_motor_thrust: float

    @classmethod
    def of(cls, c: ControllerConfig, q: QuadrotorConfig) -> MixerParameters:
        return cls(
            c.rate_gain_xy, c.rate_gain_z, q.inertia_xx, q.inertia_yy, q.inertia_zz,
            q.arm_length / math.sqrt(2.0), q.yaw_moment_coefficient, q.min_motor_thrust,
            q.max_motor_thrust,
        )  # fmt: skip


class InnerLoopParameters(NamedTuple):
    """Everything :func:`inner_loop_update` reads: the three stages' parameters, the controller
    period [s] and the tracker's hover timeout [s]."""

    tracker: TrackerParameters
    controller: ControllerParameters
    mixer: MixerParameters
    period: float
    hover_timeout: float


# The PX4-style velocity loop's state array (float64): the LOOP_* layout (its timing, the
# command, thrust and rate command, the velocity integral) and the yaw setpoint after it.
PX4_YAW_SETPOINT = LOOP_SIZE  # [rad] integrated from the yaw-rate command
PX4_SIZE = LOOP_SIZE + 1


class Px4Parameters(NamedTuple):
    """The PX4-style velocity controller's gains and limits (:class:`~curvitrack.sim.
    vehicle_config.Px4VelocityConfig`, PX4's parameter names there), with the thrust fractions'
    scale: ``full_thrust`` [N] (all rotors at full thrust) and ``hover`` (the hover fraction)."""

    kp_xy: float
    ki_xy: float
    kd_xy: float
    kp_z: float
    ki_z: float
    kd_z: float
    xy_vel_max: float
    z_vel_max_up: float
    z_vel_max_dn: float
    tan_tilt: float
    thr_min: float
    thr_max: float
    thr_xy_marg: float
    hover: float
    full_thrust: float
    gravity: float

    @classmethod
    def of(cls, c: Px4VelocityConfig, q: QuadrotorConfig) -> Px4Parameters:
        hover = q.mass * q.gravity / q.max_total_thrust if c.thr_hover is None else c.thr_hover
        return cls(
            c.xy_vel_p_acc, c.xy_vel_i_acc, c.xy_vel_d_acc, c.z_vel_p_acc, c.z_vel_i_acc,
            c.z_vel_d_acc, c.xy_vel_max, c.z_vel_max_up, c.z_vel_max_dn, c.tan_tilt, c.thr_min,
            c.thr_max, c.thr_xy_marg, hover, q.max_total_thrust, q.gravity,
        )  # fmt: skip


class Px4LoopParameters(NamedTuple):
    """Everything :func:`px4_update` reads: the velocity controller's parameters, the attitude
    stage's (:class:`ControllerParameters`: attitude gains, rate and thrust limits), the rate
    loop and mixer's, and the velocity controller's period [s]."""

    px4: Px4Parameters
    controller: ControllerParameters
    mixer: MixerParameters
    period: float


def as_record(parameters: tuple[Any, ...]) -> NDArray[np.void]:
    """A parameter tuple (float fields, or nested parameter tuples) as a (1,) structured array
    with the same field names, for :func:`advance_uav`."""

    def dtype(values: tuple[Any, ...]) -> np.dtype[np.void]:
        fields = values._fields  # type: ignore[attr-defined]  # a NamedTuple's
        return np.dtype(
            [
                (name, dtype(value) if isinstance(value, tuple) else np.float64)
                for name, value in zip(fields, values, strict=True)
            ]
        )

    def flat(values: tuple[Any, ...]) -> tuple[Any, ...]:
        return tuple(flat(v) if isinstance(v, tuple) else float(v) for v in values)

    return record_array([flat(parameters)], dtype(parameters))


@compiled
def set_rotation(s: NDArray[np.float64]) -> None:
    """R_wb row-major into ``s[STATE_ROTATION:]`` from the unit quaternion in ``s``."""
    q, r = STATE_QUATERNION, STATE_ROTATION
    w, x, y, z = s[q], s[q + 1], s[q + 2], s[q + 3]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    s[r], s[r + 1], s[r + 2] = 1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)
    s[r + 3], s[r + 4], s[r + 5] = 2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)
    s[r + 6], s[r + 7], s[r + 8] = 2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)


@compiled
def heading_of(s: NDArray[np.float64]) -> float:
    """Yaw about +z [rad] in [-pi, pi] of the plant state ``s``."""
    return math.atan2(s[STATE_ROTATION + 3], s[STATE_ROTATION])


@compiled
def plant_step(
    s: NDArray[np.float64], p: PlantParameters, dt: float,
    c1: float, c2: float, c3: float, c4: float,
) -> None:  # fmt: skip
    """Advance the plant state ``s`` in place by ``dt`` [s] with rotor thrust commands
    ``c1..c4`` [N] (clipped to the rotor limits): the integration that
    :mod:`curvitrack.sim.quadrotor` describes."""
    lo, hi = p.min_motor_thrust, p.max_motor_thrust
    blend = 1.0 - math.exp(-dt / p.motor_time_constant)
    m = STATE_MOTORS
    f1 = s[m] + blend * (min(max(c1, lo), hi) - s[m])
    f2 = s[m + 1] + blend * (min(max(c2, lo), hi) - s[m + 1])
    f3 = s[m + 2] + blend * (min(max(c3, lo), hi) - s[m + 2])
    f4 = s[m + 3] + blend * (min(max(c4, lo), hi) - s[m + 3])
    s[m], s[m + 1], s[m + 2], s[m + 3] = f1, f2, f3, f4
    thrust = f1 + f2 + f3 + f4
    tau_x = p.lever * (f1 + f2 - f3 - f4)
    tau_y = p.lever * (-f1 + f2 + f3 - f4)
    tau_z = p.yaw_moment_coefficient * (f1 - f2 + f3 - f4)

    # Euler's equation, body frame.
    jx, jy, jz = p.inertia_xx, p.inertia_yy, p.inertia_zz
    w = STATE_BODY_RATES
    rp, rq, rr = s[w], s[w + 1], s[w + 2]
    rp_new = rp + dt * (tau_x - (jz - jy) * rq * rr) / jx
    rq_new = rq + dt * (tau_y - (jx - jz) * rr * rp) / jy
    rr_new = rr + dt * (tau_z - (jy - jx) * rp * rq) / jz
    s[w], s[w + 1], s[w + 2] = rp_new, rq_new, rr_new

    # Attitude: q <- q * exp(omega dt / 2), exact for constant omega over the step.
    q = STATE_QUATERNION
    w0, x0, y0, z0 = s[q], s[q + 1], s[q + 2], s[q + 3]
    norm = math.sqrt(rp_new * rp_new + rq_new * rq_new + rr_new * rr_new)
    half = 0.5 * norm * dt
    if norm > 1e-12:
        sin_ratio = math.sin(half) / norm
        dw, dx, dy, dz = math.cos(half), rp_new * sin_ratio, rq_new * sin_ratio, rr_new * sin_ratio
    else:
        dw, dx, dy, dz = 1.0, 0.5 * dt * rp_new, 0.5 * dt * rq_new, 0.5 * dt * rr_new
    qw = w0 * dw - x0 * dx - y0 * dy - z0 * dz
    qx = w0 * dx + x0 * dw + y0 * dz - z0 * dy
    qy = w0 * dy - x0 * dz + y0 * dw + z0 * dx
    qz = w0 * dz + x0 * dy - y0 * dx + z0 * dw
    inv = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    s[q], s[q + 1], s[q + 2], s[q + 3] = qw * inv, qx * inv, qy * inv, qz * inv
    set_rotation(s)
    r = STATE_ROTATION

    # Translation: thrust along body z, linear drag in the body frame, gravity.
    v = STATE_VELOCITY
    vx, vy, vz = s[v], s[v + 1], s[v + 2]
    bx = s[r] * vx + s[r + 3] * vy + s[r + 6] * vz
    by = s[r + 1] * vx + s[r + 4] * vy + s[r + 7] * vz
    bz = s[r + 2] * vx + s[r + 5] * vy + s[r + 8] * vz
    fbx, fby, fbz = -p.drag_xy * bx, -p.drag_xy * by, thrust - p.drag_z * bz
    inv_m = 1.0 / p.mass
    ax = (s[r] * fbx + s[r + 1] * fby + s[r + 2] * fbz) * inv_m
    ay = (s[r + 3] * fbx + s[r + 4] * fby + s[r + 5] * fbz) * inv_m
    az = (s[r + 6] * fbx + s[r + 7] * fby + s[r + 8] * fbz) * inv_m - p.gravity
    a = STATE_ACCELERATION
    s[a], s[a + 1], s[a + 2] = ax, ay, az
    vx, vy, vz = vx + dt * ax, vy + dt * ay, vz + dt * az
    s[v], s[v + 1], s[v + 2] = vx, vy, vz
    o = STATE_POSITION
    s[o], s[o + 1], s[o + 2] = s[o] + dt * vx, s[o + 1] + dt * vy, s[o + 2] + dt * vz

    # ZYX yaw rate: (q sin(roll) + r cos(roll)) / cos(pitch).
    roll = math.atan2(s[r + 7], s[r + 8])
    cos_pitch = math.hypot(s[r + 7], s[r + 8])
    heading_rate = (rq_new * math.sin(roll) + rr_new * math.cos(roll)) / max(cos_pitch, 1e-6)
    s[STATE_HEADING_ACCELERATION] = (heading_rate - s[STATE_HEADING_RATE]) / dt
    s[STATE_HEADING_RATE] = heading_rate
    s[STATE_TIME] += dt


@compiled
def _clip(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


@compiled
def shape_jerk(
    error_x: float, error_y: float, acceleration_x: float, acceleration_y: float,
    max_acceleration: float, max_jerk: float, gain: float, braking_jerk_fraction: float,
) -> tuple[float, float]:  # fmt: skip
    """Jerk that steers a reference to a velocity target, from the velocity error e and the
    acceleration (2-D; a 1-D axis passes 0 for y and gets 0 back).

    The desired acceleration points at e with magnitude min(a_max, sqrt(2 J_b |e|), gain / 4
    |e|): the square-root branch lets the acceleration ramp to zero at the braking jerk J_b =
    braking_jerk_fraction * j_max exactly as the error closes (no overshoot), the linear branch
    makes the loop critically damped near the target. The jerk is gain * (a_des - a), clipped to
    norm j_max. With gain * dt <= 1 the acceleration stays in the ball of radius a_max (it moves
    towards a_des, which lies inside it).
    """
    error_norm = math.hypot(error_x, error_y)
    scale = 0.0
    if error_norm > 0.0:
        magnitude = min(
            max_acceleration,
            math.sqrt(2.0 * braking_jerk_fraction * max_jerk * error_norm),
            0.25 * gain * error_norm,
        )
        scale = magnitude / error_norm
    jx = gain * (scale * error_x - acceleration_x)
    jy = gain * (scale * error_y - acceleration_y)
    jerk_norm = math.hypot(jx, jy)
    if jerk_norm > max_jerk:
        shrink = max_jerk / jerk_norm
        jx, jy = shrink * jx, shrink * jy
    return jx, jy


@compiled
def tracker_reset(
    r: NDArray[np.float64], lim: TrackerParameters,
    position: NDArray[np.float64], velocity: NDArray[np.float64], heading: float,
) -> None:  # fmt: skip
    """Start the tracker state ``r`` from the UAV's position [m], velocity [m/s] (clipped to
    the speed limits) and heading [rad]."""
    vx, vy, vz = velocity[0], velocity[1], velocity[2]
    speed = math.hypot(vx, vy)
    if speed > lim.horizontal_speed:
        vx, vy = vx * lim.horizontal_speed / speed, vy * lim.horizontal_speed / speed
    r[:] = 0.0
    r[TRACKER_POSITION : TRACKER_POSITION + 3] = position
    v = TRACKER_VELOCITY
    r[v], r[v + 1], r[v + 2] = vx, vy, _clip(vz, -lim.vertical_speed, lim.vertical_speed)
    r[TRACKER_HEADING] = (heading + math.pi) % _TWO_PI - math.pi


@compiled
def tracker_step(
    r: NDArray[np.float64], lim: TrackerParameters, dt: float,
    target_x: float, target_y: float, target_z: float, heading_rate_target: float,
) -> None:  # fmt: skip
    """Advance the tracker state ``r`` by ``dt`` [s] towards the world-frame velocity target
    [m/s] and heading-rate target [rad/s]; targets beyond the speed limits are clipped first."""
    h_speed, v_speed, r_speed = lim.horizontal_speed, lim.vertical_speed, lim.heading_speed
    gain, braking = lim.acceleration_gain, lim.braking_jerk_fraction
    tx, ty = target_x, target_y
    speed = math.hypot(tx, ty)
    if speed > h_speed:
        tx, ty = tx * h_speed / speed, ty * h_speed / speed
    tz = _clip(target_z, -v_speed, v_speed)
    rate_target = _clip(heading_rate_target, -r_speed, r_speed)
    p, v, a, j = TRACKER_POSITION, TRACKER_VELOCITY, TRACKER_ACCELERATION, TRACKER_JERK
    vx, vy, vz = r[v], r[v + 1], r[v + 2]
    ax, ay, az = r[a], r[a + 1], r[a + 2]
    h_acc, h_jerk = lim.horizontal_acceleration, lim.horizontal_jerk
    jx, jy = shape_jerk(tx - vx, ty - vy, ax, ay, h_acc, h_jerk, gain, braking)
    v_acc, v_jerk = lim.vertical_acceleration, lim.vertical_jerk
    jz = shape_jerk(tz - vz, 0.0, az, 0.0, v_acc, v_jerk, gain, braking)[0]
    rate, rate_acc = r[TRACKER_HEADING_RATE], r[TRACKER_HEADING_ACCELERATION]
    r_acc, r_jerk = lim.heading_acceleration, lim.heading_jerk
    jh = shape_jerk(rate_target - rate, 0.0, rate_acc, 0.0, r_acc, r_jerk, gain, braking)[0]
    dt2, dt3 = 0.5 * dt * dt, dt * dt * dt / 6.0
    r[p] = r[p] + dt * vx + dt2 * ax + dt3 * jx
    r[p + 1] = r[p + 1] + dt * vy + dt2 * ay + dt3 * jy
    r[p + 2] = r[p + 2] + dt * vz + dt2 * az + dt3 * jz
    vx, vy, vz = vx + dt * ax + dt2 * jx, vy + dt * ay + dt2 * jy, vz + dt * az + dt2 * jz
    speed = math.hypot(vx, vy)
    if speed > h_speed:
        vx, vy = vx * h_speed / speed, vy * h_speed / speed
    r[v], r[v + 1], r[v + 2] = vx, vy, _clip(vz, -v_speed, v_speed)
    r[a], r[a + 1], r[a + 2] = ax + dt * jx, ay + dt * jy, az + dt * jz
    r[j], r[j + 1], r[j + 2] = jx, jy, jz
    heading = r[TRACKER_HEADING] + dt * rate + dt2 * rate_acc + dt3 * jh
    if not -math.pi <= heading < math.pi:
        heading = (heading + math.pi) % _TWO_PI - math.pi
    r[TRACKER_HEADING] = heading
    rate += dt * rate_acc + dt2 * jh
    r[TRACKER_HEADING_RATE] = _clip(rate, -r_speed, r_speed)
    r[TRACKER_HEADING_ACCELERATION] = rate_acc + dt * jh


@compiled
def se3_control(
    integral: NDArray[np.float64], c: ControllerParameters, dt: float,
    reference: NDArray[np.float64], position: NDArray[np.float64],
    velocity: NDArray[np.float64], rotation: NDArray[np.float64],
) -> tuple[float, float, float, float]:  # fmt: skip
    """One SE(3) control step of ``dt`` [s] (:mod:`curvitrack.sim.inner_loop`, stage 2)
    towards the tracker state ``reference``; ``rotation`` is R_wb row-major (9,);
    ``integral`` (3,) [m/s^2] is updated in place.

    The force stage is here; the attitude stage, shared with the PX4-style velocity loop, is
    :func:`attitude_control`. Returns (collective thrust [N], body-rate command p, q, r
    [rad/s]).
    """
    p, v = TRACKER_POSITION, TRACKER_VELOCITY
    ex, ey = reference[p] - position[0], reference[p + 1] - position[1]
    ez = reference[p + 2] - position[2]
    evx, evy = reference[v] - velocity[0], reference[v + 1] - velocity[1]
    evz = reference[v + 2] - velocity[2]
    limit = c.integral_limit
    ix = _clip(integral[0] + c.ki_xy * ex * dt, -limit, limit)
    iy = _clip(integral[1] + c.ki_xy * ey * dt, -limit, limit)
    iz = _clip(integral[2] + c.ki_z * ez * dt, -limit, limit)
    integral[0], integral[1], integral[2] = ix, iy, iz
    m, a = c.mass, TRACKER_ACCELERATION
    fx = m * (c.kp_xy * ex + c.kv_xy * evx + reference[a] + ix)
    fy = m * (c.kp_xy * ey + c.kv_xy * evy + reference[a + 1] + iy)
    fz = m * (c.kp_z * ez + c.kv_z * evz + reference[a + 2] + iz + c.gravity)

    # Saturation, altitude first: vertical force within limits, then the horizontal force
    # within the tilt limit and the thrust left over.
    fz = _clip(fz, c.min_vertical_force, c.max_thrust)
    horizontal = math.hypot(fx, fy)
    horizontal_max = min(fz * c.tan_tilt, math.sqrt(max(0.0, c.max_thrust**2 - fz * fz)))
    saturated = horizontal > horizontal_max
    if saturated:
        fx, fy = fx * horizontal_max / horizontal, fy * horizontal_max / horizontal
    # The jerk's tilt feed-forward only while the force is not saturated: a saturated force
    # does not follow the reference's.
    j = TRACKER_JERK
    return attitude_control(
        c, fx, fy, fz, not saturated, m * reference[j], m * reference[j + 1],
        m * reference[j + 2], reference[TRACKER_HEADING], reference[TRACKER_HEADING_RATE],
        rotation,
    )  # fmt: skip


@compiled
def attitude_control(
    c: ControllerParameters, fx: float, fy: float, fz: float, tilt_feed_forward: bool,
    force_rate_x: float, force_rate_y: float, force_rate_z: float,
    heading: float, heading_rate: float, rotation: NDArray[np.float64],
) -> tuple[float, float, float, float]:  # fmt: skip
    """The attitude stage of the SE(3) controller (Lee et al. 2010, eq. 16), shared by the
    MRS-like inner loop and the PX4-style velocity loop: from the desired force F (world ENU
    [N], already saturated), the rate of the force the reference asks for (m * jerk [N/s]; a
    tilt feed-forward, used when ``tilt_feed_forward``) and the heading reference [rad] and its
    rate [rad/s], with the attitude R_wb row-major (9,).

    Returns (collective thrust T = F . R e3 within the thrust limits [N], body-rate command
    omega_d = -K_R e_R + feed-forward, clipped [rad/s]).
    """
    f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
    b3x, b3y, b3z = fx / f_norm, fy / f_norm, fz / f_norm

    # Desired attitude R_d = [b1 b2 b3]: b3 along F, b1 closest to the reference heading.
    ch, sh = math.cos(heading), math.sin(heading)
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
    thrust = _clip(fx * r[2] + fy * r[5] + fz * r[8], c.min_thrust, c.max_thrust)

    # Feed-forward: the tilt rate that the force rate asks for (db3/dt = dF_perp/dt / |F|,
    # omega_x = -b2 . db3/dt, omega_y = b1 . db3/dt), and the heading rate as a world-z rate in
    # the body frame (R^T e3).
    ffx = ffy = 0.0
    if tilt_feed_forward:
        jx, jy, jz = force_rate_x / f_norm, force_rate_y / f_norm, force_rate_z / f_norm
        ffx = -(b2x * jx + b2y * jy + b2z * jz)
        ffy = b1x * jx + b1y * jy + b1z * jz
    max_xy, max_z = c.max_body_rate_xy, c.max_body_rate_z
    wx = _clip(-c.kr_xy * erx + ffx + heading_rate * r[6], -max_xy, max_xy)
    wy = _clip(-c.kr_xy * ery + ffy + heading_rate * r[7], -max_xy, max_xy)
    wz = _clip(-c.kr_z * erz + heading_rate * r[8], -max_z, max_z)
    return thrust, wx, wy, wz


@compiled
def mix_rotors(
    c: MixerParameters, thrust: float, command_p: float, command_q: float, command_r: float,
    body_rates: NDArray[np.float64],
) -> tuple[float, float, float, float]:  # fmt: skip
    """Rotor thrusts [N] that give ``thrust`` [N] and the torque tracking the body-rate command
    [rad/s] (:mod:`curvitrack.sim.inner_loop`, stage 3).

    When the rotors saturate, roll/pitch torque is kept before yaw torque and the collective
    is shifted (then the roll/pitch torque scaled) to fit the rotor limits.
    """
    jx, jy, jz = c.inertia_xx, c.inertia_yy, c.inertia_zz
    p, q, r = body_rates[0], body_rates[1], body_rates[2]
    tau_x = jx * c.gain_xy * (command_p - p) + (jz - jy) * q * r
    tau_y = jy * c.gain_xy * (command_q - q) + (jx - jz) * r * p
    tau_z = jz * c.gain_z * (command_r - r) + (jy - jx) * p * q
    cx, cy = tau_x / (4.0 * c.lever), tau_y / (4.0 * c.lever)
    cz = tau_z / (4.0 * c.yaw_moment_coefficient)
    u1, u2, u3, u4 = cx - cy, cx + cy, -cx + cy, -cx - cy
    lo, hi = c.min_motor_thrust, c.max_motor_thrust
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
    if abs(cz) > room:
        cz = math.copysign(max(room, 0.0), cz)
    return f1 + cz, f2 - cz, f3 + cz, f4 - cz


@compiled
def control_due(loop: NDArray[np.float64], t: float, period: float) -> tuple[float, bool]:
    """Whether a controller with the ``LOOP_*`` timing slots of ``loop`` runs at ``t`` [s]:
    (its step dt [s], 0.0 when it is not due; whether this is its first run, which steps a
    full ``period``). When due, its next run is scheduled a period on (not before ``t``)."""
    if t < loop[LOOP_NEXT_CONTROL] - 1e-9:
        return 0.0, False
    last = loop[LOOP_LAST_CONTROL]
    if math.isnan(last):
        loop[LOOP_NEXT_CONTROL] = t + period
        return period, True
    loop[LOOP_NEXT_CONTROL] += period
    if loop[LOOP_NEXT_CONTROL] <= t:
        loop[LOOP_NEXT_CONTROL] = t + period
    return max(t - last, 1e-6), False


@compiled
def hold_attitude_command(
    loop: NDArray[np.float64], t: float, thrust: float, wx: float, wy: float, wz: float
) -> None:
    """Store a controller run's output at ``t`` [s] in the ``LOOP_*`` slots of ``loop``: the
    collective thrust [N] and the body-rate command (wx, wy, wz) [rad/s], held by the rate
    loop and mixer until the controller's next run (:func:`held_rotor_commands`)."""
    w = LOOP_RATE_COMMAND
    loop[LOOP_THRUST], loop[w], loop[w + 1], loop[w + 2] = thrust, wx, wy, wz
    loop[LOOP_LAST_CONTROL] = t


@compiled
def held_rotor_commands(
    loop: NDArray[np.float64], mixer: MixerParameters, body_rates: NDArray[np.float64]
) -> tuple[float, float, float, float]:
    """Rotor thrust commands [N] of the rate loop and mixer (:func:`mix_rotors`) for the thrust
    and body-rate command held in ``loop`` (:func:`hold_attitude_command`) and the measured
    body rates (3,) [rad/s]; every plant step."""
    w = LOOP_RATE_COMMAND
    return mix_rotors(mixer, loop[LOOP_THRUST], loop[w], loop[w + 1], loop[w + 2], body_rates)


@compiled
def inner_loop_update(
    loop: NDArray[np.float64], reference: NDArray[np.float64], c: InnerLoopParameters,
    t: float, position: NDArray[np.float64], velocity: NDArray[np.float64],
    rotation: NDArray[np.float64], body_rates: NDArray[np.float64],
) -> tuple[float, float, float, float]:  # fmt: skip
    """Rotor thrust commands [N] for the plant at time ``t`` [s] (R_wb row-major (9,), the rest
    (3,) each); call it every plant step. The tracker (state ``reference``) and the SE(3)
    controller run when their period has elapsed; ``loop`` is the ``LOOP_*`` state."""
    if loop[LOOP_STARTED] == 0.0:
        tracker_reset(
            reference, c.tracker, position, velocity, math.atan2(rotation[3], rotation[0])
        )
        loop[LOOP_INTEGRAL : LOOP_INTEGRAL + 3] = 0.0
        loop[LOOP_STARTED] = 1.0
    dt, first = control_due(loop, t, c.period)
    if dt > 0.0:
        if not first:
            since = t - loop[LOOP_REFERENCE_TIME]
            if since <= c.hover_timeout:  # False while there is no reference (NaN)
                target = LOOP_TARGET_VELOCITY
                tracker_step(
                    reference, c.tracker, dt, loop[target], loop[target + 1], loop[target + 2],
                    loop[LOOP_TARGET_HEADING_RATE],
                )  # fmt: skip
            else:
                tracker_step(reference, c.tracker, dt, 0.0, 0.0, 0.0, 0.0)
        integral = loop[LOOP_INTEGRAL : LOOP_INTEGRAL + 3]
        thrust, wx, wy, wz = se3_control(
            integral, c.controller, dt, reference, position, velocity, rotation
        )
        hold_attitude_command(loop, t, thrust, wx, wy, wz)
    return held_rotor_commands(loop, c.mixer, body_rates)


@compiled
def _plant_and_loop_step(
    plant: NDArray[np.float64], dt: float, plant_parameters: PlantParameters,
    loop: NDArray[np.float64], reference: NDArray[np.float64],
    loop_parameters: InnerLoopParameters,
) -> bool:  # fmt: skip
    """One plant step of ``dt`` [s] with the inner loop's commands; False (nothing stepped) when
    a command is not finite."""
    f1, f2, f3, f4 = inner_loop_update(
        loop, reference, loop_parameters, plant[STATE_TIME],
        plant[STATE_POSITION : STATE_POSITION + 3], plant[STATE_VELOCITY : STATE_VELOCITY + 3],
        plant[STATE_ROTATION : STATE_ROTATION + 9], plant[STATE_BODY_RATES : STATE_BODY_RATES + 3],
    )  # fmt: skip
    return checked_plant_step(plant, plant_parameters, dt, f1, f2, f3, f4)


@compiled
def checked_plant_step(
    plant: NDArray[np.float64], p: PlantParameters, dt: float,
    f1: float, f2: float, f3: float, f4: float,
) -> bool:  # fmt: skip
    """:func:`plant_step` with the rotor commands ``f1..f4`` [N]; False (nothing stepped) when
    one is not finite."""
    if not (math.isfinite(f1) and math.isfinite(f2) and math.isfinite(f3) and math.isfinite(f4)):
        return False
    plant_step(plant, p, dt, f1, f2, f3, f4)
    return True


def plant_advancer(step: Callable[..., bool]) -> Callable[..., bool]:
    """The compiled loop ``advance(plant, dt, until_t, arguments) -> bool`` that steps the plant
    state ``plant`` with its controller until ``until_t`` [s]: whole steps of ``dt`` [s], then a
    last shorter one (over 1e-9 s) that lands on it exactly; False (the plant stops before that
    step) when ``step`` returns False.

    ``step(plant, h, *arguments)`` is one compiled plant step of h [s] with the controller's
    commands (``arguments``: its parameter records and state arrays). It is bound here, not
    passed at each call: numba then compiles it into the loop as a direct call, and the loop
    stays cacheable (a compiled function passed as an argument is a pointer to a Python object,
    which numba does not write to its on-disk cache).
    """

    def advance(
        plant: NDArray[np.float64], dt: float, until_t: float, arguments: tuple[Any, ...]
    ) -> bool:
        steps = math.floor((until_t - plant[STATE_TIME]) / dt + 1e-9)
        for _ in range(steps):
            if not step(plant, dt, *arguments):
                return False
        rest = until_t - plant[STATE_TIME]
        if rest > 1e-9:
            if not step(plant, rest, *arguments):
                return False
        plant[STATE_TIME] = max(plant[STATE_TIME], until_t)
        return True

    return compiled(advance)


#: :func:`plant_advancer` of the plant under the MRS-like inner loop
_advance_with_inner_loop = plant_advancer(_plant_and_loop_step)


@compiled
def advance_uav(
    plant: NDArray[np.float64], plant_record: NDArray[np.void], loop: NDArray[np.float64],
    reference: NDArray[np.float64], loop_record: NDArray[np.void], dt: float, until_t: float,
) -> bool:  # fmt: skip
    """Step plant and inner loop at ``dt`` [s] until ``until_t`` [s] (a last shorter step lands
    on it exactly); False when the inner loop's rotor commands stopped being finite.

    The parameters come as the (1,) records of :func:`as_record` (:class:`PlantParameters`,
    :class:`InnerLoopParameters`): the kernels read their fields by name as from the tuples,
    and numba checks an array's type at a call from Python in a fraction of a tuple's time.
    """
    arguments = (plant_record[0], loop, reference, loop_record[0])
    return _advance_with_inner_loop(plant, dt, until_t, arguments)


@compiled
def px4_velocity_control(
    integral: NDArray[np.float64], c: Px4Parameters, dt: float,
    target_x: float, target_y: float, target_z: float,
    velocity: NDArray[np.float64], acceleration: NDArray[np.float64],
) -> tuple[float, float, float]:  # fmt: skip
    """One step of ``dt`` [s] of the PX4-style velocity controller (:mod:`curvitrack.sim.
    px4_velocity`) towards the world velocity setpoint [m/s]; ``acceleration`` is the measured
    dv/dt [m/s^2]; ``integral`` (3,) holds K_I int(e_v) [m/s^2], updated in place.

    Setpoint limits: the horizontal norm to ``xy_vel_max``, z to [-z_vel_max_dn, z_vel_max_up].
    Acceleration setpoint a = K_P e_v + K_I int(e_v) - K_D dv/dt per axis. Thrust as fractions
    of full thrust, h / g per m/s^2 (h the hover fraction): vertical first, h (g + a_z) / g within
    [thr_min, thr_max] and leaving min(|T_xy|, thr_xy_marg) for the horizontal; then the
    horizontal h a_xy / g within the tilt limit |T_xy| <= T_z tan(tilt) and the thrust left,
    sqrt(thr_max^2 - T_z^2). Anti-windup by clamping: an axis whose thrust was cut does not
    integrate an error pushing it further. Returns the force setpoint (world ENU) [N].
    """
    tx, ty = target_x, target_y
    speed = math.hypot(tx, ty)
    if speed > c.xy_vel_max:
        tx, ty = tx * c.xy_vel_max / speed, ty * c.xy_vel_max / speed
    tz = _clip(target_z, -c.z_vel_max_dn, c.z_vel_max_up)
    ex, ey, ez = tx - velocity[0], ty - velocity[1], tz - velocity[2]
    ax = c.kp_xy * ex + integral[0] - c.kd_xy * acceleration[0]
    ay = c.kp_xy * ey + integral[1] - c.kd_xy * acceleration[1]
    az = c.kp_z * ez + integral[2] - c.kd_z * acceleration[2]

    per_acceleration = c.hover / c.gravity
    wanted_z = per_acceleration * (c.gravity + az)
    thrust_x, thrust_y = per_acceleration * ax, per_acceleration * ay
    horizontal = math.hypot(thrust_x, thrust_y)
    kept = min(horizontal, c.thr_xy_marg)
    thrust_z = min(
        _clip(wanted_z, c.thr_min, c.thr_max), math.sqrt(c.thr_max * c.thr_max - kept * kept)
    )
    horizontal_max = min(
        thrust_z * c.tan_tilt, math.sqrt(max(0.0, c.thr_max * c.thr_max - thrust_z * thrust_z))
    )
    cut = horizontal > horizontal_max
    if cut:
        thrust_x = thrust_x * horizontal_max / horizontal
        thrust_y = thrust_y * horizontal_max / horizontal

    if not (cut and ex * ax > 0.0):
        integral[0] += c.ki_xy * ex * dt
    if not (cut and ey * ay > 0.0):
        integral[1] += c.ki_xy * ey * dt
    z_cut_up, z_cut_down = wanted_z > thrust_z, wanted_z < thrust_z
    if not ((z_cut_up and ez > 0.0) or (z_cut_down and ez < 0.0)):
        integral[2] += c.ki_z * ez * dt
    f = c.full_thrust
    return f * thrust_x, f * thrust_y, f * thrust_z


@compiled
def px4_update(
    loop: NDArray[np.float64], c: Px4LoopParameters, t: float,
    velocity: NDArray[np.float64], acceleration: NDArray[np.float64],
    rotation: NDArray[np.float64], body_rates: NDArray[np.float64],
) -> tuple[float, float, float, float]:  # fmt: skip
    """Rotor thrust commands [N] of the PX4-style loop at time ``t`` [s] (R_wb row-major (9,),
    the rest (3,) each); call it every plant step. At its period: the yaw setpoint integrates
    the yaw-rate command, the velocity controller gives the force, the shared attitude stage
    (:func:`attitude_control`, the yaw-rate command as its feed-forward) the thrust and rate
    command; every step, the rate loop and mixer. ``loop`` is the ``LOOP_*`` + ``PX4_*``
    state; before the first command the setpoint is zero velocity and yaw rate."""
    if loop[LOOP_STARTED] == 0.0:
        loop[PX4_YAW_SETPOINT] = math.atan2(rotation[3], rotation[0])
        loop[LOOP_INTEGRAL : LOOP_INTEGRAL + 3] = 0.0
        loop[LOOP_STARTED] = 1.0
    dt, first = control_due(loop, t, c.period)
    if dt > 0.0:
        rate = loop[LOOP_TARGET_HEADING_RATE]
        if not first:
            yaw = loop[PX4_YAW_SETPOINT] + rate * dt
            if not -math.pi <= yaw < math.pi:
                yaw = (yaw + math.pi) % _TWO_PI - math.pi
            loop[PX4_YAW_SETPOINT] = yaw
        target = LOOP_TARGET_VELOCITY
        fx, fy, fz = px4_velocity_control(
            loop[LOOP_INTEGRAL : LOOP_INTEGRAL + 3], c.px4, dt, loop[target], loop[target + 1],
            loop[target + 2], velocity, acceleration,
        )  # fmt: skip
        thrust, wx, wy, wz = attitude_control(
            c.controller, fx, fy, fz, False, 0.0, 0.0, 0.0, loop[PX4_YAW_SETPOINT], rate, rotation
        )
        hold_attitude_command(loop, t, thrust, wx, wy, wz)
    return held_rotor_commands(loop, c.mixer, body_rates)


@compiled
def _plant_and_px4_step(
    plant: NDArray[np.float64], dt: float, plant_parameters: PlantParameters,
    loop: NDArray[np.float64], loop_parameters: Px4LoopParameters,
) -> bool:  # fmt: skip
    """One plant step of ``dt`` [s] with the PX4-style loop's commands; False (nothing stepped)
    when a command is not finite."""
    a, v = STATE_ACCELERATION, STATE_VELOCITY
    f1, f2, f3, f4 = px4_update(
        loop, loop_parameters, plant[STATE_TIME], plant[v : v + 3], plant[a : a + 3],
        plant[STATE_ROTATION : STATE_ROTATION + 9], plant[STATE_BODY_RATES : STATE_BODY_RATES + 3],
    )  # fmt: skip
    return checked_plant_step(plant, plant_parameters, dt, f1, f2, f3, f4)


#: :func:`plant_advancer` of the plant under the PX4-style velocity loop
_advance_with_px4 = plant_advancer(_plant_and_px4_step)


@compiled
def advance_px4(
    plant: NDArray[np.float64], plant_record: NDArray[np.void], loop: NDArray[np.float64],
    loop_record: NDArray[np.void], dt: float, until_t: float,
) -> bool:  # fmt: skip
    """:func:`advance_uav` for the PX4-style loop (parameters: the (1,) records of
    :class:`PlantParameters` and :class:`Px4LoopParameters`)."""
    arguments = (plant_record[0], loop, loop_record[0])
    return _advance_with_px4(plant, dt, until_t, arguments)
