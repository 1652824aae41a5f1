"""Path following for the simulated vessel: lookahead LOS guidance, speed and yaw control,
thrust allocation.

Per control update (Fossen 2021, ch. 12.4, lookahead-based LOS steering)::

    chi_d   = gamma_p - atan(e / Delta)            desired course (e: cross-track, left +)
    psi_d   = chi_d - beta_ss(kappa)               drift angle of the steady turn ahead
    r_d     = U kappa(s + U t_lead) + k_psi (psi_d - psi)         (clipped to +-max_yaw_rate)
    N       = damping(r_d) + m66 k_r (r_d - r)                    yaw moment [N m]
    X       = damping_surge(U_d) + m11 (dU_d/ds U + k_u e_U + integral k_i e_U dt)   [N]

with Delta = max(lookahead_min, lookahead_time U), U the speed over ground, e_U = U_d - U, and
m11, m66 the surge mass and yaw inertia including added mass. The commanded speed U_d is a
constant (the default) or a :class:`SpeedSchedule` of the arc length s of the closest path point
(its slope feeds the acceleration forward; a constant has none). A hull with a steering actuator
(``max_steering_moment``) takes the yaw moment there first; the rest and X go to the thrusters by
:meth:`~curvitrack.sim.vessel.VesselModel.allocate`, which keeps the yaw moment when saturated.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.errors import InputError
from curvitrack.sim.paths import Path, PathLocation
from curvitrack.sim.vessel import VesselModel, VesselState


class GuidanceConfig(Config):
    """Gains of the path-following autopilot (tuned on the scenario paths, docs/simulator.md)."""

    lookahead_min: float = Field(
        default=5.0, gt=0, description="minimum LOS lookahead distance Delta [m]"
    )
    lookahead_time: float = Field(
        default=2.5, ge=0, description="LOS lookahead per speed [s] (Delta = time * U)"
    )
    curvature_lead_time: float = Field(
        default=0.6,
        ge=0,
        description="read the path curvature this far ahead for the yaw-rate feed-forward [s]",
    )
    heading_gain: float = Field(
        default=1.2, gt=0, description="heading error to yaw-rate demand k_psi [1/s]"
    )
    yaw_rate_gain: float = Field(default=4.0, gt=0, description="yaw-rate loop bandwidth k_r [1/s]")
    max_yaw_rate: float = Field(
        default=1.0, gt=0, description="limit of the yaw-rate demand [rad/s]"
    )
    speed_gain: float = Field(
        default=1.0, gt=0, description="speed loop proportional gain k_u [1/s]"
    )
    speed_integral_gain: float = Field(
        default=0.3, ge=0, description="speed loop integral gain k_i [1/s^2]"
    )
    compensate_sideslip: bool = Field(
        default=True,
        description="steer the course, not the heading: psi_d = chi_d - beta with the drift angle "
        "beta of the steady turn at the path curvature ahead (from the sway balance, not from the "
        "measured sway: feeding the measured beta back made the heading oscillate)",
    )


class SpeedSchedule:
    """Commanded speed over ground [m/s] as a piecewise-linear function of the path's arc length.

    Args:
        s: arc lengths of the knots [m], strictly increasing, at least two.
        speed: commanded speed at each knot [m/s], > 0 and finite.

    Before the first knot and after the last the speed is held (an open path ends there; a closed
    path gives arc lengths in [0, length), so the knots should span one lap).
    """

    def __init__(self, s: ArrayLike, speed: ArrayLike) -> None:
        knots = np.asarray(s, dtype=float)
        values = np.asarray(speed, dtype=float)
        if knots.ndim != 1 or knots.shape != values.shape or len(knots) < 2:
            raise InputError("speed schedule: s and speed must be 1-D of equal length >= 2")
        if not (np.all(np.isfinite(knots)) and np.all(np.isfinite(values))):
            raise InputError("speed schedule: arc lengths and speeds must be finite")
        if np.any(np.diff(knots) <= 0.0):
            raise InputError("speed schedule: arc lengths must be strictly increasing")
        if np.any(values <= 0.0):
            raise InputError(f"speed schedule: speeds must be > 0, got min {values.min()}")
        self.s = knots
        self.speed = values
        self._s, self._v = knots.tolist(), values.tolist()

    @property
    def max_speed(self) -> float:
        """Highest commanded speed [m/s]."""
        return float(self.speed.max())

    def at(self, s: float) -> tuple[float, float]:
        """(speed [m/s], slope dU/ds [1/s]) at arc length ``s`` [m]; slope 0 outside the knots."""
        knots, values = self._s, self._v
        if s <= knots[0]:
            return values[0], 0.0
        if s >= knots[-1]:
            return values[-1], 0.0
        i = bisect.bisect_right(knots, s) - 1
        slope = (values[i + 1] - values[i]) / (knots[i + 1] - knots[i])
        return values[i] + slope * (s - knots[i]), slope


class LosGuidance:
    """Turns a path and a speed into thruster commands for one vessel.

    Args:
        model: the vessel model (its parameters give the feed-forward and the allocation).
        path: the path to follow.
        speed: commanded speed over ground [m/s], > 0, or a :class:`SpeedSchedule`.
        config: gains.
        start_index: path segment to start the projection search from (a hint that keeps the
            vessel on its own branch where the path crosses itself). The vessel's heading must
            start within pi of the path heading there; it is then compared with the path
            heading without wrapping (both are continuous).
    """

    def __init__(
        self,
        model: VesselModel,
        path: Path,
        speed: float | SpeedSchedule,
        config: GuidanceConfig | None = None,
        start_index: int | None = 0,
    ) -> None:
        self.schedule = speed if isinstance(speed, SpeedSchedule) else None
        if isinstance(speed, SpeedSchedule):
            speed = speed.at(0.0)[0]  # the run starts at arc length 0
        elif not (math.isfinite(speed) and speed > 0.0):
            raise InputError(f"speed must be > 0 and finite, got {speed}")
        self.model = model
        self.path = path
        #: the commanded speed [m/s]: the constant, or the schedule's value at the last update
        self.speed = float(speed)
        self.config = config or GuidanceConfig()
        p = model.params
        self._m11 = p.mass + p.added_mass_surge
        self._m66 = p.izz + p.added_mass_yaw
        self._hint = start_index
        self._lap_offset = 0.0  # heading added per completed lap of a closed path [rad]
        self._surge_feed_forward = model.thrust_for_speed(self.speed)  # straight-line balance [N]
        self._speed_integral = 0.0  # integral of the speed error times k_i [m/s^2 * s]
        self.location: PathLocation | None = None

    @property
    def cross_track(self) -> float:
        """Cross-track error of the last update [m], positive left of the path (0 before any)."""
        return self.location.cross_track if self.location else 0.0

    def command(self, state: VesselState, dt: float) -> tuple[float, float, float]:
        """Left/right thrust [N] and steering moment [N m] commands for ``state`` (the steering
        moment is 0 for a hull without a steering actuator); ``dt`` [s] is the time since the last
        call (integrates the speed loop)."""
        c = self.config
        loc = self.path.locate(state.x, state.y, self._hint)
        self._count_laps(loc.segment)
        self._hint = loc.segment
        self.location = loc
        u, v, r = state.surge, state.sway, state.yaw_rate
        ground_speed = math.hypot(u, v)
        surge_feed_forward = self._surge_feed_forward
        if self.schedule is not None:
            self.speed, slope = self.schedule.at(loc.s)
            # damping at the commanded speed plus the schedule's acceleration dU/ds ds/dt
            surge_feed_forward = self.model.thrust_for_speed(self.speed) + (
                self._m11 * slope * ground_speed
            )
        # course and heading demand
        lookahead = max(c.lookahead_min, c.lookahead_time * ground_speed)
        course = loc.heading + self._lap_offset - math.atan(loc.cross_track / lookahead)
        kappa = self.path.sample(loc.s + ground_speed * c.curvature_lead_time)[3]
        r_ff = ground_speed * kappa
        beta = 0.0
        if c.compensate_sideslip:
            beta = math.atan2(self.model.steady_sway(self.speed, self.speed * kappa), self.speed)
        heading_error = course - beta - state.heading
        r_d = r_ff + c.heading_gain * heading_error
        r_d = min(max(r_d, -c.max_yaw_rate), c.max_yaw_rate)
        yaw_moment = self.model.yaw_moment_for_rate(r_d) + self._m66 * c.yaw_rate_gain * (r_d - r)
        steering = self.model.clip_steering(yaw_moment)
        # speed over ground, PI with feed-forward from the straight-line damping balance
        speed_error = self.speed - ground_speed
        surge_force = surge_feed_forward + self._m11 * (
            c.speed_gain * speed_error + self._speed_integral
        )
        left, right = self.model.allocate(surge_force, yaw_moment - steering)
        # integrate only while the thrusters are not saturated in the direction of the error
        saturated = self._saturated(left, right, speed_error)
        if not saturated:
            self._speed_integral += c.speed_integral_gain * speed_error * dt
        return left, right, steering

    def _count_laps(self, index: int) -> None:
        """Keep the desired heading continuous across the closing point of a closed path.

        The path heading is continuous along one lap and the vessel's heading is continuous in
        time (both start equal), so their difference needs no wrapping as long as the lap count
        follows the index jumping from the last segment to the first (or back).
        """
        if self._hint is None or not self.path.closed:
            return
        half = len(self.path) // 2
        if index < self._hint - half:
            self._lap_offset += self.path.turn_per_lap
        elif index > self._hint + half:
            self._lap_offset -= self.path.turn_per_lap

    def _saturated(self, left: float, right: float, speed_error: float) -> bool:
        p = self.model.params
        if speed_error > 0.0:
            return max(left, right) >= p.max_forward_thrust
        return min(left, right) <= -p.max_reverse_thrust
