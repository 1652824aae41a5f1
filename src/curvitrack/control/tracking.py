"""From the MPC's plan to the vehicle: where each solve starts, and the feedback on the plan.

With ``TrackingConfig.start = "plan"`` (docs/mission.md, "Vehicle interfaces") the MPC plans
the trajectory of the vehicle as its model says it will fly, and :class:`PlanTracker` keeps it:

- **start**: each solve starts from the previous plan's state at the tick
  (:meth:`PlanTracker.start_state`), as MRS's MPC tracker does, so odometry noise, a missing
  acceleration and the vehicle's lag never enter the plan. An axis group (the horizontal
  plane, the height, the heading) restarts from the measured state when the vehicle deviates
  from the plan in it beyond ``reset_position`` (horizontal) or ``reset_height`` (vertical),
  ``reset_velocity`` or ``reset_heading``; the whole plan when it ran out or after a failure.
  At a restart the acceleration of an axis with a response time ``lag`` > 0 is the one the last
  command causes, ``(c - v) / lag`` (a first-order lag; no differenced velocity), so the
  command stays continuous.
- **command**: the MPC's command (``c = v + lag a`` of the plan, its delay and lookahead ahead:
  :class:`~curvitrack.control.mpc.LandingMPC`) plus a position feedback on the vehicle's
  deviation from the plan, ``K (p_plan - p)`` per axis with ``K = min(position_gain,
  gain_lag_product / (lag + delay))``, and a heading feedback on the plan's heading. The
  velocity noise of the odometry does not reach the command; its position noise reaches it
  times K.
- **reference**: the plan's full-state sample (:class:`~curvitrack.control.plan.PlanSample`)
  at the tick plus the delay, for vehicles that track a full state themselves.

With ``start = "measured"`` each solve starts from the measured state and the command is the
MPC's, unchanged (the paper's loop). World frame ENU, SI units.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from curvitrack.control.autopilot_config import TrackingConfig
from curvitrack.control.mission_config import VehicleLimits
from curvitrack.control.mpc import MPCResult
from curvitrack.control.plan import Plan, PlanSample
from curvitrack.control.uav_model import ACCELERATION, AXIS_ORDER, POSITION, VELOCITY, UavState
from curvitrack.geometry import wrap_to_pi

_XYZ_POSITION = POSITION[:3]
_XYZ_VELOCITY = VELOCITY[:3]
_XYZ_ACCELERATION = ACCELERATION[:3]


@dataclass(frozen=True)
class _Group:
    """Axes that restart from the measured state together, and their state columns."""

    name: str
    axes: tuple[int, ...]
    columns: NDArray[np.intp]


def _group(name: str, axes: tuple[int, ...]) -> _Group:
    columns = np.concatenate([np.arange(AXIS_ORDER * a, AXIS_ORDER * (a + 1)) for a in axes])
    return _Group(name, axes, columns)


#: the axis groups of the restart: the horizontal plane, the height, the heading
_GROUPS = (_group("horizontal", (0, 1)), _group("vertical", (2,)), _group("heading", (3,)))


def response_times(vehicle: VehicleLimits) -> NDArray[np.float64]:
    """(4,) the vehicle's response times [s] in the MPC's axis order (x, y, z, heading; the
    heading rate is taken as followed at once)."""
    lag = vehicle.horizontal_lag
    return np.array([lag, lag, vehicle.vertical_response_time, 0.0])


def command_delays(vehicle: VehicleLimits) -> NDArray[np.float64]:
    """(4,) the vehicle's command delays [s] in the MPC's axis order (x, y, z, heading): the
    horizontal delay for x, y and the heading, the vertical one for z."""
    delay = vehicle.command_delay
    return np.array([delay, delay, vehicle.vertical_delay, delay])


class PlanTracker:
    """The start state of each solve and the feedback on the plan (module docstring).

    Args:
        config: the tracking settings.
        vehicle: the vehicle's response times, delay and acceleration bounds.
        dt: the MPC's prediction step dt_p [s].
    """

    def __init__(self, config: TrackingConfig, vehicle: VehicleLimits, dt: float) -> None:
        self.config = config
        self._dt = dt
        self._lags = response_times(vehicle)
        self._delays = command_delays(vehicle)
        self._max_acceleration = np.array(
            [vehicle.max_horizontal_acceleration] * 2 + [vehicle.max_vertical_acceleration]
        )
        with np.errstate(divide="ignore", over="ignore"):
            limit = config.gain_lag_product / (self._lags[:3] + self._delays[:3])
        self._gains = np.minimum(config.position_gain, limit)
        self.reset()

    @property
    def following_plan(self) -> bool:
        """Whether solves start from the plan (``start = "plan"``)."""
        return self.config.start == "plan"

    @property
    def gains(self) -> NDArray[np.float64]:
        """(3,) the position feedback gains [1/s] of x, y, z."""
        return self._gains.copy()

    def reset(self) -> None:
        """Forget the plan (a new flight)."""
        self._plan: Plan | None = None
        #: how many times the plan restarted from the measured state since the reset
        self.restarts = 0

    def forget(self) -> None:
        """Drop the plan: the next solve starts from the measured state (after a failure)."""
        self._plan = None

    def start_state(
        self, t: float, measured: NDArray[np.float64], last_command: NDArray[np.float64] | None
    ) -> NDArray[np.float64]:
        """The state (12,) the solve at ``t`` [s] starts from: the plan's, with each axis group
        (horizontal, vertical, heading) that deviated from it restarted from the ``measured``
        state, its accelerations the ones the ``last_command`` (3,) [m/s] causes (module
        docstring)."""
        if not self.following_plan:
            return measured
        plan = self._plan
        if plan is None or t > plan.end:
            self.restarts += plan is not None
            return self._restarted(measured, measured.copy(), _GROUPS, last_command)
        start = plan.state_at(t)
        deviated = [group for group in _GROUPS if self._deviated(group, start, measured)]
        if not deviated:
            return start
        self.restarts += 1
        return self._restarted(measured, start, deviated, last_command)

    def _restarted(
        self,
        measured: NDArray[np.float64],
        start: NDArray[np.float64],
        groups: Sequence[_Group],
        last_command: NDArray[np.float64] | None,
    ) -> NDArray[np.float64]:
        """``start`` with the ``groups`` taken from ``measured``; an axis that lags gets the
        acceleration its last command causes, (c - v) / lag, within the bounds."""
        for group in groups:
            start[group.columns] = measured[group.columns]
            for axis in group.axes:
                lag = self._lags[axis]
                if axis < 3 and lag > 0.0 and last_command is not None:
                    caused = (last_command[axis] - measured[_XYZ_VELOCITY[axis]]) / lag
                    bound = self._max_acceleration[axis]
                    start[_XYZ_ACCELERATION[axis]] = min(max(caused, -bound), bound)
        return start

    def _deviated(
        self, group: _Group, planned: NDArray[np.float64], measured: NDArray[np.float64]
    ) -> bool:
        c = self.config
        if group.name == "heading":
            error = wrap_to_pi(float(planned[UavState.HEADING] - measured[UavState.HEADING]))
            return abs(error) > c.reset_heading
        axes = list(group.axes)
        error_p = planned[_XYZ_POSITION[axes]] - measured[_XYZ_POSITION[axes]]
        error_v = planned[_XYZ_VELOCITY[axes]] - measured[_XYZ_VELOCITY[axes]]
        position_bound = c.reset_position if group.name == "horizontal" else c.reset_height
        return bool(
            np.linalg.norm(error_p) > position_bound or np.linalg.norm(error_v) > c.reset_velocity
        )

    def keep(self, t: float, start: NDArray[np.float64], result: MPCResult) -> None:
        """Keep the solve at ``t`` [s] from ``start``: the plan the next solves start from
        (``start = "plan"``) and the full-state reference is sampled from."""
        self._plan = Plan(t, start.copy(), result.inputs, result.states, self._dt)

    def command(
        self, start: NDArray[np.float64], measured: NDArray[np.float64], result: MPCResult
    ) -> tuple[NDArray[np.float64], float]:
        """The velocity (3,) [m/s] and heading rate [rad/s] to send: the MPC's command plus
        the feedback on the vehicle's deviation from the plan's ``start`` (module docstring)."""
        velocity = np.asarray(result.velocity_command, dtype=float)
        rate = result.heading_rate_command
        if not self.following_plan:
            return velocity, rate
        error = start[_XYZ_POSITION] - measured[_XYZ_POSITION]
        velocity_error = start[_XYZ_VELOCITY] - measured[_XYZ_VELOCITY]
        heading_error = wrap_to_pi(float(start[UavState.HEADING] - measured[UavState.HEADING]))
        return (
            velocity + self._gains * error + self.config.velocity_gain * velocity_error,
            rate + self.config.heading_gain * heading_error,
        )

    def reference(self, t: float) -> PlanSample | None:
        """The plan's full-state sample at ``t`` plus the command delay [s] (its z position,
        velocity and acceleration at ``t`` plus the vertical delay); None without a plan
        (before the first solve, or after a failure)."""
        plan = self._plan
        if plan is None:
            return None
        horizontal, vertical = float(self._delays[0]), float(self._delays[2])
        sample = plan.sample(t + horizontal)
        if vertical == horizontal:
            return sample
        return sample.with_vertical(plan.sample(t + vertical))
