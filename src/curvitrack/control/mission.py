"""The landing mission: a state machine that turns the USV prediction into the MPC's reference.

Modes (:class:`Mode`)::

    SEARCH --marker acquired--> FOLLOW --landing requested--> LANDING --gear on deck--> TOUCHDOWN
      ^                           ^  |                          |
      |                           |  +--marker lost-->SEARCH    +--marker unseen > 0.5 s,
      +------ not acquired -------+-- ABORT (climb to follow height) <-- offset or rangefinder check
    any mode --predictor/MPC failure--> BRAKE (brake and climb) --after failure_brake_time--> SEARCH

LANDING has three phases (:class:`LandingPhase`): DESCENT from the follow height to the gate
height, HOLD at the gate height until the touchdown gate opens (horizontal offset now and
predicted at touchdown small, relative speed small, marker fresh), FINAL descent onto the deck.
During LANDING and TOUCHDOWN the mission hands the MPC the deck's predicted height and vertical
speed, which activates the paper's J2 (velocity matching near the deck, eq. of f with h_d = 1.1).

Per control tick the caller passes the time, the UAV state (the MPC's 12-state layout
``[x, vx, ax, y, vy, ay, z, vz, az, heading, heading_rate, heading_acc]``, world frame ENU), the
deck forecast over the MPC horizon (:class:`DeckForecast`, from any predictor, or ``None``), the
time the marker was last seen and the rangefinder reading. The mission returns a
:class:`MissionOutput`: the reference (N, 12) for the MPC, ``deck_z``/``deck_vz`` or ``None``, the
mode and the events of the tick. It never imports :mod:`curvitrack.sim`; it runs on a real vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.checks import first_non_finite
from curvitrack.control.mission_config import (
    MissionConfig,
    VehicleLimits,
    check_feasible,
    height_to_see,
)
from curvitrack.control.mission_references import (
    HeightProfile,
    braking_line,
    search_spiral,
    track_deck,
)
from curvitrack.control.uav_model import N_STATES, UavState
from curvitrack.errors import InputError
from curvitrack.geometry import unwrap_headings
from curvitrack.prediction.base import PosePrediction
from curvitrack.prediction.heave import HeavePrediction

#: indices into the MPC's 12-state layout (:class:`~curvitrack.control.uav_model.UavState`)
X, VX, AX, Y, VY, AY, Z, VZ, AZ, HEADING, HEADING_RATE, HEADING_ACC = UavState


class Mode(StrEnum):
    SEARCH = "search"
    FOLLOW = "follow"
    LANDING = "landing"
    TOUCHDOWN = "touchdown"
    ABORT = "abort"
    BRAKE = "brake"


class LandingPhase(StrEnum):
    DESCENT = "descent"
    HOLD = "hold"
    FINAL = "final"


_FORECAST_FIELDS = ("t", "x", "y", "z", "vx", "vy", "vz", "heading", "heading_rate")


@dataclass(frozen=True)
class DeckForecast:
    """The deck centre's predicted motion at the MPC's reference times (world frame ENU, SI units).

    Attributes:
        t: the times of the reference rows [s], strictly increasing (usually t_now + k dt_p, k
            = 1..N).
        x, y: horizontal position [m]; vx, vy: horizontal velocity [m/s] (USV predictor).
        z, vz: deck surface height [m] and its rate [m/s] (heave predictor).
        heading [rad], heading_rate [rad/s]: the USV's yaw and yaw rate.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    z: NDArray[np.float64]
    vx: NDArray[np.float64]
    vy: NDArray[np.float64]
    vz: NDArray[np.float64]
    heading: NDArray[np.float64]
    heading_rate: NDArray[np.float64]

    def __post_init__(self) -> None:
        values = [np.asarray(getattr(self, name), dtype=float) for name in _FORECAST_FIELDS]
        for name, value in zip(_FORECAST_FIELDS, values, strict=True):
            if value.ndim != 1:
                raise InputError(f"deck forecast {name} must be 1-D, got shape {value.shape}")
            if len(value) != len(values[0]):
                raise InputError(
                    f"deck forecast {name} has {len(value)} samples, t has {len(values[0])}"
                )
        for name, value in zip(_FORECAST_FIELDS, values, strict=True):
            index = first_non_finite(value)
            if index >= 0:
                raise InputError(f"deck forecast {name} is not finite at index {index}")
            object.__setattr__(self, name, value)
        n = len(values[0])
        if n == 0:
            raise InputError("deck forecast is empty")
        t = self.t
        if n > 1 and not (t[1:] > t[:-1]).all():
            bad = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
            raise InputError(f"deck forecast t is not strictly increasing at index {bad}")

    @classmethod
    def from_prediction(
        cls, pose: PosePrediction, heave: HeavePrediction | None = None
    ) -> DeckForecast:
        """The forecast from a USV predictor's output and, optionally, the heave predictor's.

        x, y, heading and their rates come from ``pose``; the deck height z and its rate vz from
        ``heave`` when given (its times must be ``pose.t``), else from ``pose`` (the USV
        predictor's own z, e.g. CurviTrack's constant vertical velocity).
        """
        if heave is None:
            z, vz = pose.pose[:, 2], pose.velocity[:, 2]
        else:
            # np.allclose(heave.t, pose.t, atol=1e-9) without its overhead (finite times)
            if (
                heave.t.shape != pose.t.shape
                or not (np.abs(heave.t - pose.t) <= 1e-9 + 1e-5 * np.abs(pose.t)).all()
            ):
                raise InputError("the heave prediction's times differ from the pose prediction's")
            z, vz = heave.z, heave.vz
        return cls(
            t=pose.t,
            x=pose.pose[:, 0],
            y=pose.pose[:, 1],
            z=z,
            vx=pose.velocity[:, 0],
            vy=pose.velocity[:, 1],
            vz=vz,
            heading=pose.pose[:, 3],
            heading_rate=pose.velocity[:, 3],
        )

    def __len__(self) -> int:
        return len(self.t)

    def position_at(self, time: float) -> tuple[float, float, float]:
        """Deck centre (x, y, z) [m] at ``time``: linear inside the forecast, constant velocity
        outside."""
        if time <= self.t[0]:
            dt = time - self.t[0]
            return (
                float(self.x[0] + self.vx[0] * dt),
                float(self.y[0] + self.vy[0] * dt),
                float(self.z[0] + self.vz[0] * dt),
            )
        if time >= self.t[-1]:
            dt = time - self.t[-1]
            return (
                float(self.x[-1] + self.vx[-1] * dt),
                float(self.y[-1] + self.vy[-1] * dt),
                float(self.z[-1] + self.vz[-1] * dt),
            )
        return (
            float(np.interp(time, self.t, self.x)),
            float(np.interp(time, self.t, self.y)),
            float(np.interp(time, self.t, self.z)),
        )


@dataclass(frozen=True)
class MissionEvent:
    """Something the mission did or noticed at time ``t`` [s]; ``kind`` is a short name."""

    t: float
    kind: str
    detail: str = ""


@dataclass(frozen=True)
class MissionInputs:
    """What the mission takes per control tick (world frame ENU, SI units), checked on creation.

    Attributes:
        t: time [s], finite (not decreasing between ticks: checked by the mission).
        uav_state: (12,) UAV state, layout :class:`~curvitrack.control.uav_model.UavState`.
        forecast: the deck's predicted motion at the reference times (N = the MPC horizon), or
            ``None`` when no fresh predictor output exists.
        marker_seen_at: time [s] of the latest marker measurement, not after ``t``; ``None`` if
            never seen.
        rangefinder_height: distance from the landing gear down to the surface below [m], >= 0,
            or None.
    """

    t: float
    uav_state: NDArray[np.float64]
    forecast: DeckForecast | None
    marker_seen_at: float | None
    rangefinder_height: float | None = None

    def __post_init__(self) -> None:
        t = self.t
        if not math.isfinite(t):
            raise InputError(f"mission time t must be finite, got {t}")
        state = np.asarray(self.uav_state, dtype=float)
        if state.shape != (N_STATES,):
            raise InputError(f"uav_state must have shape ({N_STATES},), got {state.shape}")
        if first_non_finite(state) >= 0:
            bad = np.flatnonzero(~np.isfinite(state))
            raise InputError(f"uav_state is not finite at index {int(bad[0])}")
        object.__setattr__(self, "uav_state", state)
        seen = self.marker_seen_at
        if seen is not None and not (math.isfinite(seen) and seen <= t + 1e-9):
            raise InputError(f"marker_seen_at must be a finite time not after t = {t}, got {seen}")
        height = self.rangefinder_height
        if height is not None and not (math.isfinite(height) and height >= 0):
            raise InputError(f"rangefinder_height must be finite and >= 0, got {height}")


@dataclass(frozen=True)
class MissionOutput:
    """What one mission tick hands to the MPC.

    Attributes:
        reference: (N, 12) desired UAV states at the forecast's times (MPC layout).
        deck_z, deck_vz: (N,) for the MPC's J2: the UAV state height at which the gear touches
            the deck (deck surface + gear height) [m], and the vertical velocity J2 makes the UAV
            match [m/s]: the deck's heave rate plus the descent profile's rate relative to the
            deck (so in the waiting region at the gate the UAV rides the heave, and in the final
            descent it approaches at ``final_descent_speed`` relative to the moving deck; with
            the bare heave rate J2 (alpha_L 1200) would hold the UAV in the waiting region).
            ``None`` outside landing (J2 off).
        mode, phase: the mode after this tick and, in LANDING, its phase.
        events: what happened during this tick.
    """

    reference: NDArray[np.float64]
    deck_z: NDArray[np.float64] | None
    deck_vz: NDArray[np.float64] | None
    mode: Mode
    phase: LandingPhase | None
    events: tuple[MissionEvent, ...]


@dataclass
class LandingAttempt:
    """One landing attempt: start and end time [s], outcome ``"touchdown"`` / ``"abort"`` /
    None (running)."""

    start: float
    end: float | None = None
    outcome: str | None = None
    reason: str = ""


@dataclass
class _Estimate:
    """The tick's view of the deck relative to the UAV."""

    deck_now: tuple[float, float, float] | None
    offset: float  # horizontal UAV-deck distance now [m] (inf without a forecast)
    height: float  # gear height above the deck [m]
    geometric_height: float | None  # the same from odometry and the deck forecast
    # the deck's height under the gear as the rangefinder measures it minus the forecast's [m]
    # (geometric height - rangefinder height); None without a reading within
    # rangefinder_tolerance
    deck_correction: float | None = None
    # a fresh rangefinder reading that disagrees with the geometric height by more than
    # rangefinder_tolerance: the surface below the gear is not the deck
    rangefinder_off_deck: bool = False


@dataclass
class LandingMission:
    """Search, follow, land, abort and retry (see the module docstring).

    Args:
        config: the mission's numbers.
        vehicle: what the vehicle can do; the mission is checked against it (InputError if not
            feasible).
        horizon_dt: the MPC's prediction step dt_p [s]; horizon_steps: its horizon Mp.
    """

    config: MissionConfig
    vehicle: VehicleLimits
    horizon_dt: float
    horizon_steps: int
    mode: Mode = field(default=Mode.SEARCH, init=False)
    phase: LandingPhase | None = field(default=None, init=False)
    attempts: list[LandingAttempt] = field(default_factory=list, init=False)
    events: list[MissionEvent] = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        check_feasible(self.config, self.vehicle)
        if not (math.isfinite(self.horizon_dt) and self.horizon_dt > 0.0):
            raise InputError(
                f"horizon_dt must be a positive number of seconds, got {self.horizon_dt}"
            )
        if int(self.horizon_steps) != self.horizon_steps or self.horizon_steps < 2:
            raise InputError(f"horizon_steps must be an integer >= 2, got {self.horizon_steps}")
        self._tau = self.horizon_dt * np.arange(1, self.horizon_steps + 1, dtype=np.float64)
        self._landing_requested = False
        self._scheduled: float | None = None
        self._t_prev: float | None = None
        self._mode_since = 0.0
        # the landing / climb profile: the gear's planned height above the deck [m]
        self._profile = HeightProfile.hold(0.0)
        self._last_deck: tuple[float, float, float] | None = None
        self._final_descending = True  # False while a lost marker holds the final descent
        self._committed = False  # the final descent went below the commit height, marker seen
        # the last rangefinder correction of the forecast's deck height that agreed with the
        # geometry [m] (_Estimate.deck_correction), kept over ticks without one (_reference)
        self._deck_correction = 0.0
        self._brake_from: NDArray[np.float64] | None = None
        self._search_centre: tuple[float, float] | None = None
        self._abort_requested = False

    # ----------------------------------------------------------------- requests from the caller
    def start_landing(self) -> None:
        """Request a landing now; it starts as soon as the UAV has followed for
        ``min_follow_time``."""
        self._landing_requested = True

    def schedule_landing(self, time: float) -> None:
        """Request a landing at ``time`` [s] (the caller draws it, e.g. at random while
        following)."""
        if not math.isfinite(time):
            raise InputError(f"landing time must be finite, got {time}")
        self._scheduled = float(time)

    def request_abort(self) -> None:
        """The operator's abort: cancel the landing request; at the next tick a landing (or a
        touchdown) in progress ends and the UAV climbs back to the follow height (mode ABORT)."""
        self._landing_requested = False
        self._scheduled = None
        self._abort_requested = True

    def report_failure(self, t: float, source: str, detail: str = "") -> None:
        """A predictor or MPC failure at ``t``: log it, brake and climb (mode BRAKE) for a while."""
        if self.mode is Mode.LANDING:
            self._end_attempt(t, "abort", f"{source} failure")
        self._log(t, "failure", f"{source}: {detail}" if detail else source)
        self._enter(Mode.BRAKE, t)

    def brake_command(
        self, t: float, uav_state: ArrayLike, lookahead: float
    ) -> tuple[NDArray[np.float64], float]:
        """Velocity command (3,) [m/s] and heading rate [rad/s] for a tick without an MPC solution:
        the BRAKE mode's braking line (the one braking rule, :func:`braking_line`) ``lookahead``
        [s] after ``t`` [s], from the state at which the braking began (``uav_state`` if now).
        """
        if not (math.isfinite(lookahead) and lookahead >= 0.0):
            raise InputError(f"lookahead must be a finite time >= 0 s, got {lookahead}")
        state = np.asarray(uav_state, dtype=float)
        row = self._brake_reference(t, state, np.array([lookahead]))[0]
        return row[[VX, VY, VZ]], 0.0

    # ----------------------------------------------------------------- the tick
    def step(
        self,
        t: float,
        uav_state: ArrayLike,
        forecast: DeckForecast | None,
        marker_seen_at: float | None,
        rangefinder_height: float | None = None,
    ) -> MissionOutput:
        """:meth:`update` with the fields of :class:`MissionInputs` as arguments."""
        return self.update(
            MissionInputs(
                t, np.asarray(uav_state, dtype=float), forecast, marker_seen_at, rangefinder_height
            )
        )

    def update(self, inputs: MissionInputs) -> MissionOutput:
        """Advance the state machine to ``inputs.t`` [s] and build the MPC's reference.

        Raises:
            InputError: time going backwards, a forecast not of the MPC horizon's length.
        """
        t, state, forecast = inputs.t, inputs.uav_state, inputs.forecast
        if self._t_prev is not None and t < self._t_prev:
            raise InputError(f"mission time went backwards: t = {t} after {self._t_prev}")
        if forecast is not None and len(forecast) != self.horizon_steps:
            raise InputError(
                f"deck forecast has {len(forecast)} samples, the MPC horizon {self.horizon_steps}"
            )
        first_event = len(self.events)
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        if self._scheduled is not None and t >= self._scheduled:
            self._scheduled = None
            self.start_landing()
        seen_at, rangefinder_height = inputs.marker_seen_at, inputs.rangefinder_height
        age = math.inf if seen_at is None else t - seen_at
        estimate = self._estimate(t, state, forecast, rangefinder_height)
        if estimate.deck_now is not None:
            self._last_deck = estimate.deck_now
        if estimate.deck_correction is not None:
            self._deck_correction = estimate.deck_correction
        if self._abort_requested:
            self._operator_abort(t, estimate)
        self._transition(t, dt, state, forecast, age, estimate)
        reference, deck_z, deck_vz = self._reference(t, state, forecast, estimate)
        return MissionOutput(
            reference, deck_z, deck_vz, self.mode, self.phase, tuple(self.events[first_event:])
        )

    # ----------------------------------------------------------------- transitions
    def _transition(self, t, dt, state, forecast, age, estimate) -> None:
        c = self.config
        acquired = forecast is not None and age <= c.acquire_max_age
        lost = forecast is None or age > c.abort_timeout
        if self.mode is Mode.BRAKE:
            if t - self._mode_since >= c.failure_brake_time:
                self._enter(Mode.SEARCH, t)
        if self.mode is Mode.SEARCH:
            if acquired:
                self._log(t, "acquired")
                self._enter(Mode.FOLLOW, t)
        elif self.mode is Mode.FOLLOW:
            if lost:
                self._log(t, "lost", f"marker unseen for {age:.2f} s")
                self._enter(Mode.SEARCH, t)
            elif (
                self._landing_requested
                and len(self.attempts) < c.max_attempts
                and t - self._mode_since >= c.min_follow_time
            ):
                self.attempts.append(LandingAttempt(start=t))
                self._log(t, "landing_started", f"attempt {len(self.attempts)}")
                self._profile = self._wait_profile(
                    min(estimate.height, c.follow_height), c.gate_height
                )
                self._enter(Mode.LANDING, t)
                self.phase = LandingPhase.DESCENT
        elif self.mode is Mode.LANDING:
            self._landing(t, dt, state, forecast, age, estimate)
        elif self.mode is Mode.TOUCHDOWN:  # keep pressing down until the gear rests on the deck
            self._profile = self._profile.advance(dt)
        elif self.mode is Mode.ABORT:
            self._profile = self._profile.advance(dt)
            if estimate.height >= c.follow_height - c.height_tolerance:
                self._log(t, "climb_complete")
                self._enter(Mode.FOLLOW if acquired else Mode.SEARCH, t)

    def _landing(self, t, dt, state, forecast, age, estimate) -> None:
        c = self.config
        if self._committed:
            self._profile = self._profile.advance(dt)
            self._check_touchdown(t, estimate)
            return
        if forecast is None or age > c.abort_timeout:
            self._abort(t, estimate, f"marker unseen for more than {c.abort_timeout} s")
            return
        if self.phase in (LandingPhase.DESCENT, LandingPhase.HOLD):
            # wait no lower than the gate, and high enough to keep the deck in view at the
            # current offset (a UAV lagging in a turn climbs instead of losing the marker)
            target = min(c.follow_height, max(c.gate_height, self._view_height(estimate.offset)))
            self._profile = self._wait_profile(self._profile.height, target).advance(dt)
            self.phase = (
                LandingPhase.HOLD if self._profile.height <= c.gate_height else LandingPhase.DESCENT
            )
        if self.phase is LandingPhase.HOLD:
            reason = self.gate_refusal(t, state, forecast, age, estimate)
            if reason is None:
                self._log(t, "gate_open")
                self.phase = LandingPhase.FINAL
                self._profile = self._final_profile(self._profile.height)
            return
        if self.phase is LandingPhase.FINAL:
            # descend only while the marker is seen: a marker lost in the final descent stops it
            # there (the UAV sinks its stopping distance), it is not flown blind into the
            # commit height while the abort timer runs
            seen = age <= c.gate_marker_age
            if seen:
                self._profile = self._final_profile(self._profile.height).advance(dt)
                # committed only by the UAV's own height, with the marker in view
                self._committed = estimate.height <= c.final_commit_height
            elif self._final_descending:
                # lost: hold where the UAV is (the profile leads it); it stops within its
                # stopping distance, above the deck since it is above the commit height
                self._profile = HeightProfile.hold(max(self._profile.height, estimate.height))
            self._final_descending = seen
            if estimate.offset > c.final_abort_offset:
                self._abort(
                    t, estimate, f"offset {estimate.offset:.2f} m above {c.final_abort_offset} m"
                )
            elif estimate.rangefinder_off_deck:
                self._abort(t, estimate, "rangefinder does not see the deck")
            else:
                self._check_touchdown(t, estimate)

    def _view_height(self, offset: float) -> float:
        """Gear height [m] above the deck that keeps the deck centre ``view_margin`` inside the
        camera's narrow footprint at horizontal offset ``offset`` [m]."""
        v = self.vehicle
        narrow = min(v.camera_fov_x_deg, v.camera_fov_y_deg)
        return height_to_see(offset, self.config.view_margin, narrow) - v.camera_height

    def _check_touchdown(self, t: float, estimate: _Estimate) -> None:
        """End the attempt as a touchdown when the gear is on the deck within the success radius."""
        c = self.config
        if estimate.height <= c.success_height and estimate.offset <= c.success_radius:
            self._end_attempt(t, "touchdown", f"offset {estimate.offset:.2f} m")
            self._landing_requested = False
            self._log(t, "touchdown", f"offset {estimate.offset:.2f} m")
            self._enter(Mode.TOUCHDOWN, t)
            # press down from where the gear is: a final descent held for a lost marker left a
            # hold profile above the deck, which TOUCHDOWN would otherwise keep (the UAV hovered
            # a few centimetres above the deck until it drifted off; docs/mission.md)
            self._profile = self._final_profile(min(self._profile.height, estimate.height))

    def gate_refusal(
        self,
        t: float,
        state: NDArray[np.float64],
        forecast: DeckForecast,
        age: float,
        estimate: _Estimate,
    ) -> str | None:
        """Why the touchdown gate stays shut now, or ``None`` when the final descent may start.

        Checks the marker's age, that the UAV waits at the gate height, the horizontal offset now,
        the relative speed, and the offset predicted at touchdown: the UAV extrapolated at constant
        velocity against the deck forecast, ``gate_height / final_descent_speed`` seconds ahead.
        """
        c = self.config
        if age > c.gate_marker_age:
            return f"marker {age:.2f} s old"
        if estimate.height > c.gate_height + c.height_tolerance:
            return f"height {estimate.height:.2f} m above the gate"
        if estimate.offset > c.gate_offset:
            return f"offset {estimate.offset:.2f} m"
        rel_vx = state[VX] - float(np.interp(t, forecast.t, forecast.vx))
        rel_vy = state[VY] - float(np.interp(t, forecast.t, forecast.vy))
        if math.hypot(rel_vx, rel_vy) > c.gate_relative_speed:
            return f"relative speed {math.hypot(rel_vx, rel_vy):.2f} m/s"
        ahead = (estimate.height + c.touchdown_press) / c.final_descent_speed
        deck_x, deck_y, _ = forecast.position_at(t + ahead)
        predicted = math.hypot(
            state[X] + state[VX] * ahead - deck_x, state[Y] + state[VY] * ahead - deck_y
        )
        if predicted > c.gate_offset:
            return f"predicted offset at touchdown {predicted:.2f} m"
        return None

    def _operator_abort(self, t: float, estimate: _Estimate) -> None:
        self._abort_requested = False
        if self.mode is Mode.LANDING:
            self._abort(t, estimate, "abort requested")
        elif self.mode is Mode.TOUCHDOWN:  # lift off again; the attempt stays a touchdown
            self._log(t, "abort", "abort requested after touchdown")
            self._profile = self._climb_profile(estimate.height)
            self._enter(Mode.ABORT, t)

    def _abort(self, t: float, estimate: _Estimate, reason: str) -> None:
        self._end_attempt(t, "abort", reason)
        self._log(t, "abort", reason)
        self._profile = self._climb_profile(estimate.height)
        self._enter(Mode.ABORT, t)
        if len(self.attempts) >= self.config.max_attempts and self._landing_requested:
            self._landing_requested = False
            self._log(t, "attempts_exhausted", f"{len(self.attempts)} attempts")

    def _end_attempt(self, t: float, outcome: str, reason: str) -> None:
        attempt = self.attempts[-1]
        attempt.end, attempt.outcome, attempt.reason = t, outcome, reason

    def _enter(self, mode: Mode, t: float) -> None:
        self.mode, self._mode_since = mode, t
        self.phase = None
        self._committed, self._final_descending = False, True
        self._brake_from = None
        if mode is Mode.SEARCH:
            self._search_centre = None

    def _log(self, t: float, kind: str, detail: str = "") -> None:
        self.events.append(MissionEvent(t, kind, detail))

    # ----------------------------------------------------------------- estimates
    def _estimate(self, t, state, forecast, rangefinder_height) -> _Estimate:
        gear_z = state[Z] - self.config.gear_height
        if forecast is None:
            deck_z = 0.0 if self._last_deck is None else self._last_deck[2]
            height = rangefinder_height if rangefinder_height is not None else gear_z - deck_z
            return _Estimate(None, math.inf, height, None)
        deck = forecast.position_at(t)
        geometric = gear_z - deck[2]
        offset = math.hypot(state[X] - deck[0], state[Y] - deck[1])
        if rangefinder_height is None:
            return _Estimate(deck, offset, geometric, geometric)
        correction = geometric - rangefinder_height
        if abs(correction) > self.config.rangefinder_tolerance:
            return _Estimate(deck, offset, rangefinder_height, geometric, None, True)
        return _Estimate(deck, offset, rangefinder_height, geometric, correction)

    # ----------------------------------------------------------------- references
    def _reference(self, t, state, forecast, estimate):
        c = self.config
        tau = self._tau
        if self.mode is Mode.BRAKE or (forecast is None and self.mode is not Mode.SEARCH):
            return self._brake_reference(t, state), None, None
        if self.mode is Mode.SEARCH:
            return self._search_reference(t, state, forecast), None, None
        if self.mode is Mode.FOLLOW:
            return (
                self._track(
                    forecast, state, np.full_like(tau, c.follow_height), np.zeros_like(tau)
                ),
                None,
                None,
            )
        h, dh = self._profile.sample(tau)
        if self.mode is Mode.ABORT:
            return self._track(forecast, state, h, dh), None, None
        # From the final descent on, the gear's height is flown above the deck the rangefinder
        # measures (the estimate's height), not above the forecast's: a forecast deck a few
        # centimetres high would otherwise hold the UAV hovering above the real one. A tick
        # without a reading that agrees with the geometry (none fresh, or one further than
        # rangefinder_tolerance from it) keeps the last correction: falling back to the
        # forecast's deck there moved the reference by the whole correction (after a touchdown,
        # with the UAV's drifted state estimate putting the gear inside the deck, it rose by
        # 0.28 m and the UAV hovered above the deck until it drifted off; docs/mission.md).
        correction = self._deck_correction if self._final_descent_started() else 0.0
        deck_z = forecast.z + (c.gear_height + correction)
        return self._track(forecast, state, h + correction, dh), deck_z, forecast.vz + dh

    def _final_descent_started(self) -> bool:
        """Whether the touchdown gate has opened in this attempt (LANDING FINAL or TOUCHDOWN)."""
        return self.mode is Mode.TOUCHDOWN or (
            self.mode is Mode.LANDING and self.phase is LandingPhase.FINAL
        )

    # the profiles of the gear's height above the deck [m] (HeightProfile)
    def _wait_profile(self, height: float, target: float) -> HeightProfile:
        """Descent or hold: towards the waiting height at the descent / climb speed."""
        c = self.config
        return HeightProfile(height, target, c.descent_speed, c.climb_speed)

    def _final_profile(self, height: float) -> HeightProfile:
        """The final descent at ``final_descent_speed`` down to ``-touchdown_press``; the
        approach speed is kept until contact (the world, not the profile, ends it)."""
        c = self.config
        speed = c.final_descent_speed
        return HeightProfile(height, -c.touchdown_press, speed, 0.0, rate_at_target=-speed)

    def _climb_profile(self, height: float) -> HeightProfile:
        """Abort: climb at ``climb_speed`` back to the follow height (from above: at once)."""
        c = self.config
        return HeightProfile(height, c.follow_height, math.inf, c.climb_speed)

    def _track(self, forecast: DeckForecast, state, h, dh) -> NDArray[np.float64]:
        """Follow the deck with the gear ``h`` [m] above it, rising at ``dh`` [m/s]."""
        return track_deck(forecast, float(state[HEADING]), self.config.gear_height + h, dh)

    def _search_reference(self, t, state, forecast) -> NDArray[np.float64]:
        """An Archimedean spiral at the search height around the predicted (or last known) deck."""
        c = self.config
        tau = self._tau
        if forecast is not None:
            centre_x, centre_y, deck_z = forecast.x, forecast.y, forecast.z
            heading = unwrap_headings(float(state[HEADING]), forecast.heading)
        else:
            if self._search_centre is None:
                self._search_centre = (
                    (state[X], state[Y]) if self._last_deck is None else self._last_deck[:2]
                )
            centre_x = np.full_like(tau, self._search_centre[0])
            centre_y = np.full_like(tau, self._search_centre[1])
            deck_z = np.full_like(tau, 0.0 if self._last_deck is None else self._last_deck[2])
            heading = np.full_like(tau, state[HEADING])
        ref = np.zeros((len(tau), N_STATES))
        ref[:, X], ref[:, Y], ref[:, VX], ref[:, VY] = search_spiral(
            t - self._mode_since, tau, centre_x, centre_y, pitch=c.search_spiral_pitch,
            speed=c.search_speed, max_radius=c.search_max_radius,
        )  # fmt: skip
        ref[:, Z] = deck_z + c.gear_height + c.search_height
        ref[:, HEADING] = heading
        return ref

    def _brake_reference(
        self, t: float, state: NDArray[np.float64], tau: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """Brake at the vehicle's horizontal acceleration bound along a straight line and climb
        to the follow height above the last known deck (:func:`braking_line`), from the state at
        the braking's start; rows ``tau`` [s] (default: the horizon) after ``t``."""
        c = self.config
        if self._brake_from is None:
            self._brake_from = state.copy()
            self._brake_t0 = t
        deck_z = 0.0 if self._last_deck is None else self._last_deck[2]
        return braking_line(
            self._brake_from,
            t - self._brake_t0 + (self._tau if tau is None else tau),
            self.vehicle.max_horizontal_acceleration,
            c.climb_speed,
            deck_z + c.gear_height + c.follow_height,
        )
