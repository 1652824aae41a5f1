"""The UAV's autopilot: USV predictor, heave predictor, landing mission and MPC behind one tick.

Per control tick (20-50 Hz) the caller hands :meth:`Autopilot.tick` the time, the UAV's state
(the MPC's 12-state layout of :mod:`curvitrack.control.uav_model`, world frame ENU, SI units)
and the measurements that arrived since the previous tick (types of
:mod:`curvitrack.prediction.measurements`, in arrival order). The tick

1. feeds the deck measurements to the USV predictor (paper, "USV Prediction Model") and the pose
   sensors' deck heights to the heave predictor (:class:`~curvitrack.prediction.heave.
   HeavePredictor`, after Gupta et al. 2022); keeps the latest rangefinder reading;
2. forecasts the deck at the MPC's reference times t + m dt_p (m = 1..Mp) while the marker was
   seen within ``forecast_coast_limit``: x, y, heading from the USV predictor, z and vz from the
   heave predictor (``heave_predictor`` False: from the USV predictor) -> :class:`DeckForecast`;
3. steps the mission (:class:`~curvitrack.control.mission.LandingMission`), which turns the
   forecast into the MPC's reference and, while landing, the deck height and rate of the paper's
   J2 (velocity matching near the deck);
4. solves the MPC (paper eq. 8-10) from the previous plan's state or the measured one, with
   the vehicle's response in its model, and adds the feedback on the vehicle's deviation from
   the plan (:class:`~curvitrack.control.tracking.PlanTracker`, docs/mission.md "Vehicle
   interfaces");
5. bounds the command by the vehicle's speed and acceleration, whatever produced it
   (:class:`~curvitrack.control.command_limits.CommandLimiter`), and returns it with the
   plan's full-state sample for vehicles that track one.

One failure policy: the predictors and the MPC only report (an exception, an MPC status
``fallback: ...``, a non-finite command); the autopilot hands every failure to the mission
(:meth:`LandingMission.report_failure`: mode BRAKE, an attempt in progress aborts) and commands
the mission's brake-and-climb velocity for that tick. The caller's own errors are
:class:`InputError`: a non-finite or wrongly shaped state, time going backwards, a measurement of
an unknown type, of a sensor the autopilot is not configured for, or from the future. The command
is always finite.

This module never imports :mod:`curvitrack.sim`: it runs on real vehicles.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.checks import as_finite, first_non_finite
from curvitrack.control.autopilot_config import AutopilotConfig
from curvitrack.control.command_limits import CommandLimiter
from curvitrack.control.forecast import DeckForecast
from curvitrack.control.mission import LandingMission
from curvitrack.control.mission_types import LandingPhase, MissionEvent, MissionInputs, Mode
from curvitrack.control.mpc import LandingMPC
from curvitrack.control.plan import PlanSample
from curvitrack.control.tracking import PlanTracker, command_delays, response_times
from curvitrack.control.uav_model import N_STATES, VELOCITY, UavState
from curvitrack.control.warm_up import WarmUpConfig, fly_synthetic_deck
from curvitrack.errors import InputError
from curvitrack.prediction.base import Predictor
from curvitrack.prediction.heave import HeavePrediction, HeavePredictor
from curvitrack.prediction.measurements import (
    SENSOR_TYPES,
    ImuMeasurement,
    Measurement,
    PoseMeasurement,
    PositionMeasurement,
    RangefinderMeasurement,
    arrival_time,
)
from curvitrack.prediction.registry import make_predictor, method_config

#: What :meth:`Autopilot.tick` takes.
AutopilotMeasurement = Measurement | RangefinderMeasurement
_DECK_TYPES = (PoseMeasurement, PositionMeasurement, ImuMeasurement)
_VELOCITY_XYZ = VELOCITY[:3]
#: tolerance on time comparisons [s] (clock sums of float steps)
_TIME_EPS = 1e-9


@dataclass(frozen=True)
class Command:
    """The autopilot's output for one tick (world frame ENU, SI units).

    Attributes:
        t: the tick's time [s].
        velocity: (3,) the world velocity command [m/s] for the vehicle (always finite, within
            the vehicle's speed bounds, changed from the previous one by at most its
            acceleration bounds times the time between them).
        heading_rate: the heading-rate command [rad/s] (finite, within the MPC's heading
            bounds likewise).
        mode, phase: the mission's mode after the tick and, in LANDING, its phase.
        events: what the mission did or noticed during the tick (failures included).
        mpc_status: the MPC's status ("optimal", "relaxed", "fallback: ..."), or "not solved"
            when the MPC raised.
        solve_time_s: MPC wall time [s].
        marker_age: time since the marker was last seen [s] (inf before the first sighting).
        braking: True when a failure replaced the MPC's command by the mission's brake command.
        forecast: the deck forecast the mission got (None: no fresh marker, or a failure).
        planned_states: (Mp, 12) the MPC's predicted states at t + m dt_p (None when
            braking).
        reference: the plan's full-state sample at t plus the command delay, for vehicles that
            track a full-state reference (None when braking).
        limited: True when the vehicle's bounds changed the command.
    """

    t: float
    velocity: NDArray[np.float64]
    heading_rate: float
    mode: Mode
    phase: LandingPhase | None
    events: tuple[MissionEvent, ...]
    mpc_status: str
    solve_time_s: float
    marker_age: float
    braking: bool
    forecast: DeckForecast | None
    planned_states: NDArray[np.float64] | None = None
    reference: PlanSample | None = None
    limited: bool = False


class Autopilot:
    """USV predictor, heave predictor, mission and MPC (module docstring).

    Args:
        config: predictor, sensors, heave switch, mission, MPC and the vehicle's limits.

    Raises:
        InputError: a predictor that cannot fuse the configured sensors, a mission the vehicle
            cannot fly.
    """

    def __init__(self, config: AutopilotConfig) -> None:
        self.config = config
        vehicle = config.vehicle
        self.tracker = PlanTracker(config.tracking, vehicle, config.mpc.dt_p)
        # the paper's loop has no model of the response; the delay applies to both
        modelled = self.tracker.following_plan
        self.mpc = LandingMPC(
            config.mpc,
            response_times(vehicle) if modelled else np.zeros(4),
            command_delays(vehicle),
        )
        self._tau = config.mpc.dt_p * np.arange(
            1, config.mpc.prediction_horizon + 1, dtype=np.float64
        )
        #: the MPC command's time ahead [s]; a failure's brake command is taken as far ahead
        self._lookahead = config.mpc.dt_p * config.mpc.command_lookahead_steps
        self.limiter = CommandLimiter(vehicle, config.mpc.constraints.heading, self._lookahead)
        self.reset()

    def reset(self) -> None:
        """Forget the deck, the mission's progress and the MPC's warm start (a new flight)."""
        c = self.config
        self.predictor: Predictor = make_predictor(
            c.predictor, method_config(c.predictor, sensors=c.sensors)
        )
        self.heave = HeavePredictor(c.heave) if c.heave_predictor else None
        self.mission = LandingMission(c.mission, c.vehicle, c.mpc.dt_p, c.mpc.prediction_horizon)
        self.mpc.reset()
        self.tracker.reset()
        self.limiter.reset()
        self.failures: list[str] = []
        self.rejected_ranges = 0
        self._t: float | None = None
        self._seen_at: float | None = None
        self._range: RangefinderMeasurement | None = None

    def warm_up(self, config: WarmUpConfig | None = None) -> None:
        """Load (the first time on a machine: compile) the compiled kernels of :meth:`tick`
        before the flight, by flying a twin of this autopilot (same configuration) through a
        synthetic follow-and-land (:func:`~curvitrack.control.warm_up.fly_synthetic_deck`), and
        the MPC's fallback (:meth:`LandingMPC.warm_up`). This autopilot's state is not touched.
        Call it before the first tick: otherwise the first detection, the heave predictor's
        first fit and the first landing each stall their tick (docs/mission.md)."""
        twin = Autopilot(self.config)
        fly_synthetic_deck(twin, config if config is not None else WarmUpConfig())
        twin.mpc.warm_up()

    # ----------------------------------------------------------------- requests
    def request_landing(self) -> None:
        """Land as soon as the UAV has followed the deck for the mission's min_follow_time."""
        self.mission.start_landing()

    def abort(self) -> None:
        """Cancel the landing; one in progress ends at the next tick and the UAV climbs."""
        self.mission.request_abort()

    @property
    def marker_seen_at(self) -> float | None:
        """Time [s] of the latest marker (AprilTag) measurement, None if never seen."""
        return self._seen_at

    # ----------------------------------------------------------------- the tick
    def tick(
        self, t: float, uav_state: ArrayLike, measurements: Iterable[AutopilotMeasurement] = ()
    ) -> Command:
        """One control tick at time ``t`` [s] (module docstring).

        Args:
            t: time [s], finite, not before the previous tick.
            uav_state: (12,) UAV state, MPC layout (:mod:`curvitrack.control.uav_model`).
            measurements: what arrived since the previous tick, in arrival order, none arriving
                after ``t``.

        Raises:
            InputError: bad time, state or measurement (module docstring); nothing is applied.
        """
        state = self._check_tick(t, uav_state)
        batch = [self._check_measurement(t, m) for m in measurements]
        self._t = t
        first_event = len(self.mission.events)
        limited_before = self.limiter.limited
        for measurement in batch:
            self._take(t, measurement)
        forecast = self._forecast(t)
        out = self.mission.update(MissionInputs(t, state, forecast, self._seen_at, self._height(t)))
        start = self.tracker.start_state(t, state, self.limiter.previous)
        try:
            result = self.mpc.solve(start, out.reference, out.deck_z, out.deck_vz)
            status, solve_time, planned = result.status, result.solve_time_s, result.states
            velocity, rate = self.tracker.command(start, state, result)
        except InputError as error:  # e.g. a reference that overflowed: the MPC reports it
            status, solve_time, planned = f"fallback: not solved ({error})", 0.0, None
            velocity, rate = np.full(3, math.nan), math.nan
        braking = status.startswith("fallback") or not (
            first_non_finite(velocity) < 0 and math.isfinite(rate)
        )
        if braking:
            self._fail(t, "mpc", status)
            self.tracker.forget()
            velocity, rate = self.mission.brake_command(t, state, self._lookahead)
        else:
            self.tracker.keep(t, start, result)
        velocity, rate = self.limiter.limit(
            t, velocity, rate, state[_VELOCITY_XYZ], float(state[UavState.HEADING_RATE])
        )
        return Command(
            t=t,
            velocity=np.asarray(velocity, dtype=float),
            heading_rate=float(rate),
            mode=self.mission.mode,
            phase=self.mission.phase,
            events=tuple(self.mission.events[first_event:]),
            mpc_status=status,
            solve_time_s=solve_time,
            marker_age=math.inf if self._seen_at is None else t - self._seen_at,
            braking=braking,
            forecast=forecast,
            planned_states=None if braking else planned,
            reference=None if braking else self.tracker.reference(t),
            limited=self.limiter.limited > limited_before,
        )

    # ----------------------------------------------------------------- internals
    def _check_tick(self, t: float, uav_state: ArrayLike) -> NDArray[np.float64]:
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise InputError(f"tick time must be a number, got {t!r}") from None
        if not math.isfinite(t):
            raise InputError(f"tick time must be finite, got {t}")
        if self._t is not None and t < self._t:
            raise InputError(f"tick time went backwards: t = {t} s after {self._t} s")
        return as_finite("uav_state", uav_state, (N_STATES,))

    def _check_measurement(self, t: float, measurement: object) -> AutopilotMeasurement:
        kind = type(measurement)
        if kind is not RangefinderMeasurement and kind not in _DECK_TYPES:
            raise InputError(
                f"unknown measurement type {kind.__name__}; the autopilot takes "
                f"{', '.join(k.__name__ for k in (*_DECK_TYPES, RangefinderMeasurement))}"
            )
        checked = cast(AutopilotMeasurement, measurement)  # exactly one of those (just checked)
        if kind is not RangefinderMeasurement:
            if checked.sensor not in self.config.sensors:
                raise InputError(
                    f"sensor {checked.sensor!r} is not configured; configured: "
                    f"{', '.join(self.config.sensors)}"
                )
            if SENSOR_TYPES[checked.sensor] is not kind:
                raise InputError(
                    f"sensor {checked.sensor!r} must deliver "
                    f"{SENSOR_TYPES[checked.sensor].__name__}, got {kind.__name__}"
                )
        arrived = arrival_time(checked)
        if not arrived <= t + _TIME_EPS:  # also catches a NaN arrival time
            raise InputError(
                f"{kind.__name__} arriving at {arrived} s is after the tick time {t} s"
            )
        return checked

    def _take(self, t: float, measurement: AutopilotMeasurement) -> None:
        if isinstance(measurement, RangefinderMeasurement):  # exact types (_check_measurement)
            if math.isfinite(measurement.height) and measurement.height >= 0.0:
                self._range = measurement
            else:
                self.rejected_ranges += 1
            return
        try:
            self.predictor.update(measurement)
        except Exception as error:  # a numerical failure inside the filter
            self._fail(t, "predictor", f"update: {error}")
            return
        if measurement.sensor == "apriltag" and math.isfinite(measurement.t):
            self._seen_at = max(measurement.t, self._seen_at or -math.inf)
        if self.heave is not None and type(measurement) is PoseMeasurement:
            self.heave.update(measurement.t, measurement.z)  # rejects bad samples itself

    def _forecast(self, t: float) -> DeckForecast | None:
        seen = self._seen_at
        fresh = seen is not None and t - seen <= self.config.forecast_coast_limit
        if not (self.predictor.initialised and fresh):
            return None
        times = t + self._tau
        try:
            return DeckForecast.from_prediction(
                self.predictor.predict_at(times), self._heave_at(times)
            )
        except Exception as error:
            self._fail(t, "predictor", f"forecast: {error}")
            return None

    def _heave_at(self, times: NDArray[np.float64]) -> HeavePrediction | None:
        """The heave predictor's z, vz at ``times`` [s]; None when it is off or has no sample."""
        heave = self.heave
        if heave is None or heave.t is None:
            return None
        return heave.predict(times - heave.t)

    def _height(self, t: float) -> float | None:
        """The latest rangefinder height [m] if it is fresh (``rangefinder_max_age``)."""
        reading = self._range
        if reading is None or t - reading.t > self.config.rangefinder_max_age:
            return None
        return reading.height

    def _fail(self, t: float, source: str, detail: str) -> None:
        self.failures.append(f"{t:.2f} {source}: {detail}")
        self.mission.report_failure(t, source, detail)
