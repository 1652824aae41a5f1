"""Angles, rotations and frames: the one place for wrap-to-pi.

Conventions (docs/conventions.md): world frame ENU (x east, y north, z up); body frame x
forward, y left, z up; heading is the yaw about +z, counter-clockwise from +x, in radians,
wrapped to [-pi, pi). Nautical headings (clockwise from north, degrees) are converted at the
I/O boundary only, with :func:`heading_from_nautical_deg`.
"""

from __future__ import annotations

import math
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.compiled import compiled

TWO_PI = 2.0 * math.pi


@overload
def wrap_to_pi(angle: float) -> float: ...
@overload
def wrap_to_pi(angle: NDArray[Any]) -> NDArray[np.float64]: ...
@overload
def wrap_to_pi(angle: ArrayLike) -> NDArray[np.float64] | float: ...
def wrap_to_pi(angle: ArrayLike) -> NDArray[np.float64] | float:
    """Wrap angles [rad] to [-pi, pi). Scalars (0-d arrays too) give a float, arrays an array."""
    if type(angle) is float:  # Python's float % is numpy's mod: the same result, 10x cheaper
        return (angle + math.pi) % TWO_PI - math.pi
    wrapped = np.mod(np.asarray(angle, dtype=float) + math.pi, TWO_PI) - math.pi
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped


@overload
def angle_difference(a: float, b: float) -> float: ...
@overload
def angle_difference(a: NDArray[Any], b: ArrayLike) -> NDArray[np.float64]: ...
@overload
def angle_difference(a: ArrayLike, b: NDArray[Any]) -> NDArray[np.float64]: ...
@overload
def angle_difference(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64] | float: ...
def angle_difference(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64] | float:
    """Smallest signed difference ``a - b`` [rad], in [-pi, pi)."""
    return wrap_to_pi(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))


def unwrap_headings(
    start: float, headings: ArrayLike, out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Headings [rad] (N,) shifted by multiples of 2 pi into a continuous sequence whose first
    value lies within pi of ``start`` [rad] (each step the short way round): the one heading
    unwrap of the project (MPC references, the mission's deck tracking). ``out`` (N,), which
    may be ``headings`` itself, takes the result instead of a new array.

    A sequence that is continuous already (every step, the first one from ``start``, below
    3 rad < pi in size: the usual case, e.g. a reference the mission unwrapped) is its own
    unwrap and is returned as it is; otherwise the result is ``start`` plus the running sum of
    the wrapped steps."""
    headings = np.asarray(headings, dtype=float)
    if out is None:
        out = np.empty_like(headings)
    _unwrap_into(float(start), headings, out)
    return out


@compiled
def _unwrap_into(start: float, headings: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """:func:`unwrap_headings` into ``out`` (which may be ``headings``)."""
    n = headings.shape[0]
    continuous = True
    previous = start
    for i in range(n):
        step = headings[i] - previous
        previous = headings[i]
        # NaN and inf fail the test
        if not (-3.0 < step < 3.0):
            continuous = False
            break
    if continuous:
        if out is not headings:
            out[:] = headings
        return
    previous, total = start, 0.0
    for i in range(n):
        heading = headings[i]
        total += (heading - previous + math.pi) % TWO_PI - math.pi  # the step, wrapped
        previous = heading
        out[i] = start + total


@overload
def heading_from_nautical_deg(course_deg: float) -> float: ...
@overload
def heading_from_nautical_deg(course_deg: NDArray[Any]) -> NDArray[np.float64]: ...
@overload
def heading_from_nautical_deg(course_deg: ArrayLike) -> NDArray[np.float64] | float: ...
def heading_from_nautical_deg(course_deg: ArrayLike) -> NDArray[np.float64] | float:
    """Nautical heading (deg, clockwise from north) -> ENU heading (rad, CCW from east)."""
    return wrap_to_pi(np.deg2rad(90.0 - np.asarray(course_deg, dtype=float)))


def body_to_world_xy(heading: ArrayLike, vx_body: ArrayLike, vy_body: ArrayLike):
    """Rotate body-frame planar vectors to the world frame; vectorised over ``heading``."""
    c, s = np.cos(heading), np.sin(heading)
    return c * vx_body - s * vy_body, s * vx_body + c * vy_body


def world_to_body_xy(heading: ArrayLike, vx_world: ArrayLike, vy_world: ArrayLike):
    """Rotate world-frame planar vectors to the body frame; vectorised over ``heading``."""
    c, s = np.cos(heading), np.sin(heading)
    return c * vx_world + s * vy_world, -s * vx_world + c * vy_world


def rotation_zyx(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """Rotation ``R_wb`` (3 x 3) from ZYX Euler angles [rad]: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def euler_zyx_from_rotation(rotation: NDArray[np.float64]) -> tuple[float, float, float]:
    """Inverse of :func:`rotation_zyx`: (roll, pitch, yaw) [rad] of a rotation matrix."""
    pitch = -math.asin(max(-1.0, min(1.0, float(rotation[2, 0]))))
    roll = math.atan2(float(rotation[2, 1]), float(rotation[2, 2]))
    yaw = math.atan2(float(rotation[1, 0]), float(rotation[0, 0]))
    return roll, pitch, float(wrap_to_pi(yaw))


def quaternion_from_euler_zyx(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """Unit quaternion ``(x, y, z, w)`` (ROS order) of :func:`rotation_zyx` (roll, pitch, yaw
    [rad])."""
    cr, sr = math.cos(roll / 2.0), math.sin(roll / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The ZYX yaw [rad, CCW from +x, in [-pi, pi)] of a quaternion ``(x, y, z, w)`` (need not be
    normalised; the heading of a pose message)."""
    return float(wrap_to_pi(math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)))
