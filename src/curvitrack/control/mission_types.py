"""What the landing mission takes and gives (world frame ENU, SI units).

- :class:`MissionInputs`: one control tick's time, UAV state, deck forecast, marker age and
  rangefinder reading, checked on creation;
- :class:`MissionOutput`: the MPC's reference and J2's deck rows, the mode and the tick's events;
- :class:`Mode`, :class:`LandingPhase`: the state machine's modes and the landing's phases;
- :class:`MissionEvent` with its :class:`EventKind`, and :class:`LandingAttempt` with its
  :class:`AttemptOutcome`: the mission's log.

The enums are string-valued (:class:`enum.StrEnum`): a member equals, formats and serialises
(JSON, CSV) as its value, so logs, tables and stored studies read plain strings such as
``"gate_open"`` and ``"touchdown"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from curvitrack.checks import as_finite
from curvitrack.control.forecast import DeckForecast
from curvitrack.control.uav_model import N_STATES
from curvitrack.errors import InputError


class Mode(StrEnum):
    """The mission's mode (the state machine of :mod:`curvitrack.control.mission`)."""

    SEARCH = "search"
    FOLLOW = "follow"
    LANDING = "landing"
    TOUCHDOWN = "touchdown"
    ABORT = "abort"
    BRAKE = "brake"


class LandingPhase(StrEnum):
    """The phases of LANDING: descent to the gate height, hold there, final descent."""

    DESCENT = "descent"
    HOLD = "hold"
    FINAL = "final"


class EventKind(StrEnum):
    """What a :class:`MissionEvent` reports."""

    ACQUIRED = "acquired"  # SEARCH -> FOLLOW: a fresh marker and a forecast
    LOST = "lost"  # FOLLOW -> SEARCH: the marker unseen for longer than abort_timeout
    LANDING_STARTED = "landing_started"  # FOLLOW -> LANDING (detail: the attempt's number)
    GATE_OPEN = "gate_open"  # LANDING: the touchdown gate opened, the final descent starts
    TOUCHDOWN = "touchdown"  # LANDING -> TOUCHDOWN: the gear on the deck within success_radius
    ABORT = "abort"  # LANDING or TOUCHDOWN -> ABORT (detail: why)
    CLIMB_COMPLETE = "climb_complete"  # ABORT -> FOLLOW or SEARCH: back at the follow height
    ATTEMPTS_EXHAUSTED = "attempts_exhausted"  # max_attempts used: the landing request ends
    FAILURE = "failure"  # a predictor or MPC failure -> BRAKE (detail: its source)


class AttemptOutcome(StrEnum):
    """How a :class:`LandingAttempt` ended."""

    TOUCHDOWN = "touchdown"
    ABORT = "abort"


@dataclass(frozen=True)
class MissionEvent:
    """Something the mission did or noticed at time ``t`` [s]; ``detail`` says more."""

    t: float
    kind: EventKind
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
        object.__setattr__(self, "uav_state", as_finite("uav_state", self.uav_state, (N_STATES,)))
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
    """One landing attempt: start and end time [s], its outcome (None while it runs) and the
    reason it ended."""

    start: float
    end: float | None = None
    outcome: AttemptOutcome | None = None
    reason: str = ""
