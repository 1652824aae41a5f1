"""Property test of ``Autopilot.tick`` under hostile input over a whole follow-and-land run.

A UAV follows a turning, heaving deck at 20 Hz with AprilTag poses at 30 Hz and a rangefinder;
corruptions are spliced into the stream: non-finite or huge states and measurements, measurements
from the future or of an unknown sensor, ticks that go back in time, wrongly shaped states, and
landing / abort requests at random ticks. Properties:

- every tick returns a finite command or raises :class:`InputError`, nothing else;
- a rejected tick changes nothing: a twin autopilot that gets only the accepted ticks gives
  exactly the same commands.

Example budget: ``CURVITRACK_FUZZ_EXAMPLES`` (30), derandomized (tests/conftest.py).
"""

from __future__ import annotations

import math
import os
from dataclasses import replace

import numpy as np
from hypothesis import event, given, settings
from hypothesis import strategies as st
from tests.vehicles import T650_LIMITS as VEHICLE

from curvitrack.control.autopilot import Autopilot
from curvitrack.control.autopilot_config import AutopilotConfig
from curvitrack.control.uav_model import N_STATES
from curvitrack.control.uav_model import UavState as S
from curvitrack.errors import InputError
from curvitrack.prediction.measurements import PoseMeasurement, RangefinderMeasurement

FUZZ_EXAMPLES = int(os.environ.get("CURVITRACK_FUZZ_EXAMPLES", "30"))
fuzz = settings(max_examples=FUZZ_EXAMPLES, deadline=None)

TICK, FRAME = 0.05, 1.0 / 30.0  # control period and AprilTag period [s]
TICKS = 100  # 5 s: acquisition, following and the start of a landing
BAD_VALUES = [math.nan, math.inf, -math.inf, 1e300, -1e300]


def deck(t: float) -> tuple[float, float, float, float]:
    """A deck turning at 0.2 rad/s on a 15 m circle at 3 m/s, heaving 0.2 m (x, y, z, heading)."""
    angle = 0.2 * t
    return 15 * math.sin(angle), 15 - 15 * math.cos(angle), 0.2 * math.sin(t), angle


def follower(t: float, height: float) -> np.ndarray:
    """The UAV ``height`` [m] above the deck with its velocity (a perfect tracker)."""
    x, y, z, heading = deck(t)
    state = np.zeros(N_STATES)
    state[[S.X, S.Y, S.Z, S.HEADING]] = x, y, z + height, math.remainder(heading, math.tau)
    state[[S.VX, S.VY]] = 3 * math.cos(heading), 3 * math.sin(heading)
    return state


#: one corruption of a tick: (kind, parameter)
corruption = st.one_of(
    st.tuples(
        st.just("state value"), st.tuples(st.integers(0, N_STATES - 1), st.sampled_from(BAD_VALUES))
    ),
    st.tuples(st.just("state shape"), st.sampled_from([0, 3, N_STATES + 1])),
    st.tuples(st.just("pose value"), st.tuples(st.integers(1, 4), st.sampled_from(BAD_VALUES))),
    st.tuples(st.just("pose from the future"), st.floats(1e-6, 10.0)),
    st.tuples(st.just("unknown sensor"), st.sampled_from(["uvdar", "lidar", ""])),
    st.tuples(st.just("range"), st.sampled_from([*BAD_VALUES, -1.0])),
    st.tuples(st.just("time back"), st.floats(1e-6, 1.0)),
    st.tuples(st.just("time"), st.sampled_from(BAD_VALUES)),
)


def stream(plan: dict[int, tuple[str, object]]):
    """The run's ticks ``(t, state, measurements)``, corrupted where ``plan`` says."""
    next_frame = 0.0
    for k in range(TICKS):
        t = k * TICK
        height = max(0.3, 3.0 - 0.4 * max(0.0, t - 3.0))  # following, then coming down
        poses = []
        while next_frame <= t + 1e-9:
            x, y, z, heading = deck(next_frame)
            poses.append(PoseMeasurement(next_frame, x, y, z, math.remainder(heading, math.tau)))
            next_frame += FRAME
        measurements: list = [*poses, RangefinderMeasurement(t, height - 0.1)]
        state: object = follower(t, height)
        kind, value = plan.get(k, ("clean", None))
        if kind == "state value":
            index, bad = value
            state[index] = bad
        elif kind == "state shape":
            state = np.zeros(value)
        elif kind == "pose value" and poses:
            field, bad = value
            values = list(poses[-1].values())
            values[field - 1] = bad
            measurements[len(poses) - 1] = PoseMeasurement(poses[-1].t, *values)
        elif kind == "pose from the future":
            x, y, z, heading = deck(t)
            measurements.append(PoseMeasurement(t + value, x, y, z, 0.0))
        elif kind == "unknown sensor" and poses:
            measurements[0] = replace(poses[0], sensor=value)
        elif kind == "range":
            measurements[-1] = RangefinderMeasurement(t, value)
        elif kind == "time back":
            t -= value
        elif kind == "time":
            t = value
        yield t, state, measurements


def finite(command) -> bool:
    return bool(np.isfinite(command.velocity).all() and math.isfinite(command.heading_rate))


@fuzz
@given(
    st.dictionaries(st.integers(1, TICKS - 1), corruption, max_size=12),
    st.integers(0, TICKS - 1),  # the landing request's tick
    st.one_of(st.none(), st.integers(0, TICKS - 1)),  # an abort's tick
)
def test_a_tick_gives_a_finite_command_or_an_input_error_that_changes_nothing(
    plan, land_at, abort_at
):
    config = AutopilotConfig(vehicle=VEHICLE)
    autopilot, twin = Autopilot(config), Autopilot(config)
    accepted = rejected = 0
    for k, (t, state, measurements) in enumerate(stream(plan)):
        for pilot in (autopilot, twin):
            if k == land_at:
                pilot.request_landing()
            if k == abort_at:
                pilot.abort()
        try:
            command = autopilot.tick(t, state, measurements)
        except InputError as error:
            assert str(error).strip()
            rejected += 1
            continue
        accepted += 1
        assert finite(command) and command.velocity.shape == (3,)
        same = twin.tick(t, state, measurements)
        np.testing.assert_array_equal(command.velocity, same.velocity)
        assert command.heading_rate == same.heading_rate and command.mode is same.mode
    event(f"{rejected} ticks rejected" if rejected else "no tick rejected")
    assert accepted > 0
