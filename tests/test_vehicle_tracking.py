"""The autopilot on vehicles whose velocity lags its command: the plan as a trajectory, the
MPC's model of the response, the start from the plan, and the command's bounds in every mode
(docs/mission.md, "Vehicle interfaces")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event as hypothesis_event
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.lag_vehicle import LagVehicle, chase, circling_deck, straight_deck
from tests.vehicles import T650_LIMITS

from curvitrack.control.autopilot import Autopilot
from curvitrack.control.autopilot_config import AutopilotConfig, TrackingConfig
from curvitrack.control.command_limits import CommandLimiter
from curvitrack.control.constraints import constraint_set
from curvitrack.control.mpc import LandingMPC
from curvitrack.control.mpc_config import MPCConfig
from curvitrack.control.plan import Plan
from curvitrack.control.uav_model import TripleIntegratorModel
from curvitrack.control.uav_model import UavState as S
from curvitrack.errors import InputError
from curvitrack.prediction.measurements import PoseMeasurement, RangefinderMeasurement

DT_P = 0.01


def test_the_plan_state_between_steps_is_the_integrator_stepped_exactly():
    rng = np.random.default_rng(3)
    inputs, start = rng.normal(0.0, 20.0, (40, 4)), rng.normal(0.0, 2.0, 12)
    model = TripleIntegratorModel(DT_P)
    states = model.rollout(start, inputs, 100)
    plan = Plan(10.0, start, inputs, states, DT_P)
    np.testing.assert_array_equal(plan.state_at(10.0), start)
    np.testing.assert_array_equal(plan.state_at(10.0 + 7 * DT_P), states[6])
    # 0.0437 s in: 4 steps, then 0.0037 s with the fifth jerk (a model of that step)
    between = TripleIntegratorModel(0.0037).step(states[3], inputs[4])
    np.testing.assert_allclose(plan.state_at(10.0437), between, rtol=1e-12, atol=1e-12)
    # after the plan's end the last jerk is held on
    late = TripleIntegratorModel(0.5).step(states[-1], inputs[-1])
    np.testing.assert_allclose(plan.state_at(plan.end + 0.5), late, rtol=1e-12, atol=1e-9)
    sample = plan.sample(10.05)
    np.testing.assert_array_equal(sample.velocity, states[4][[S.VX, S.VY, S.VZ]])
    assert sample.heading == states[4][S.HEADING] and sample.t == 10.05
    # a vertical axis with its own delay: z from another time of the same plan, x, y, heading kept
    split = sample.with_vertical(plan.sample(10.02))
    np.testing.assert_array_equal(split.velocity, states[[4, 4, 1], [S.VX, S.VY, S.VZ]])
    np.testing.assert_array_equal(split.position, states[[4, 4, 1], [S.X, S.Y, S.Z]])
    np.testing.assert_array_equal(split.acceleration, states[[4, 4, 1], [S.AX, S.AY, S.AZ]])
    assert (split.t, split.heading) == (sample.t, sample.heading)


def test_without_a_response_time_the_mpc_is_the_papers(make_mpc):
    """Zero response times and no delay: the paper's rows and command, bitwise."""
    rng = np.random.default_rng(5)
    state, reference = rng.normal(0.0, 1.0, 12), rng.normal(0.0, 3.0, (100, 12))
    paper = make_mpc()
    zero = LandingMPC(paper.config, np.zeros(4), 0.0)
    lagging = LandingMPC(paper.config, np.full(4, 0.3), 0.0)
    for _ in range(3):
        a, b = paper.solve(state, reference), zero.solve(state, reference)
        np.testing.assert_array_equal(a.inputs, b.inputs)
        np.testing.assert_array_equal(a.velocity_command, b.velocity_command)
        assert not np.array_equal(lagging.solve(state, reference).inputs, a.inputs)


@pytest.mark.parametrize("lag", [0.25, 0.6])
def test_the_mpc_bounds_and_sends_the_command_a_lagging_vehicle_needs(lag):
    """c = v + lag a within the speed bound at every step, its rate a + lag j within the
    acceleration bound; the command sent is c at the lookahead plus the delay."""
    config = MPCConfig(solver_time_limit_s=10.0)
    lags = np.array([lag, lag, 0.25, 0.0])
    mpc = LandingMPC(config, lags, command_delays=0.04)
    reference = np.zeros((100, 12))
    reference[:, S.X] = 30.0  # far ahead: the plan accelerates as hard as the command may
    reference[:, S.VX] = 7.9
    result = mpc.solve(np.zeros(12), reference)
    assert result.status == "optimal" and result.max_violation <= 1e-9
    states, inputs = result.states, result.inputs
    command = states[:, S.VX] + lag * states[:, S.AX]
    assert np.abs(command).max() <= 8.0 + 1e-9
    next_jerk = inputs[np.minimum(np.arange(1, 101), 39), 0]
    assert np.abs(states[:, S.AX] + lag * next_jerk).max() <= 4.0 + 1e-9
    step = config.command_lookahead_steps + 4  # 0.04 s of delay = 4 steps
    assert result.velocity_command[0] == pytest.approx(command[step - 1], abs=1e-12)
    assert mpc.solve(np.zeros(12), reference).max_violation <= 1e-9


def test_each_axis_sends_the_plan_at_its_own_delay():
    """A vertical axis that answers sooner than the tilt (PX4: z after ~0.05 s, x and y after
    ~0.19 s) gets its command from an earlier step of the same plan."""
    config = MPCConfig(solver_time_limit_s=10.0)
    lags = np.array([0.3, 0.3, 0.2, 0.0])
    reference = np.zeros((100, 12))
    reference[:, S.X], reference[:, S.VX] = 30.0, 7.9
    reference[:, S.Z], reference[:, S.VZ] = -10.0, -2.0
    same = LandingMPC(config, lags, command_delays=0.2).solve(np.zeros(12), reference)
    split = LandingMPC(config, lags, command_delays=(0.2, 0.2, 0.05, 0.2))
    result = split.solve(np.zeros(12), reference)
    np.testing.assert_array_equal(result.states, same.states)  # the same plan
    states, ahead = result.states, config.command_lookahead_steps
    horizontal, vertical = ahead + 20 - 1, ahead + 5 - 1  # 0.2 s and 0.05 s at dt_p 0.01 s
    assert result.velocity_command[0] == states[horizontal, S.VX] + 0.3 * states[horizontal, S.AX]
    assert result.velocity_command[2] == states[vertical, S.VZ] + 0.2 * states[vertical, S.AZ]
    assert result.velocity_command[0] == same.velocity_command[0]
    assert result.velocity_command[2] != same.velocity_command[2]


def test_a_bad_vehicle_response_is_an_input_error():
    with pytest.raises(InputError, match="response_times"):
        LandingMPC(MPCConfig(), (0.1, -0.2, 0.0, 0.0))
    with pytest.raises(InputError, match="prediction horizon"):
        LandingMPC(MPCConfig(), np.zeros(4), command_delays=0.99)
    with pytest.raises(InputError, match="command_delays"):
        LandingMPC(MPCConfig(), np.zeros(4), command_delays=(0.1, 0.1, -0.1, 0.1))
    with pytest.raises(ValueError, match="horizontal_response_time"):
        T650_LIMITS.model_validate({**T650_LIMITS.model_dump(), "horizontal_response_time": -1})


@pytest.mark.parametrize("tau", [0.05, 0.2, 0.45, 0.6])
@pytest.mark.parametrize("speed", [2.0, 5.0])
def test_on_a_lagging_vehicle_told_its_lag_the_gap_closes_and_stays_closed(tau, speed):
    """The issue's vehicle: velocity through a first-order lag, the deck straight ahead, the
    UAV 6 m behind; and a deck turning on a 25 m circle."""
    for deck in (straight_deck(speed), circling_deck(speed, 25.0)):
        flight = chase(deck, LagVehicle(tau), 30.0)
        gap = flight.after(20.0, flight.gap)
        assert np.abs(gap).max() <= 0.1, (tau, speed)
        assert flight.after(20.0, flight.distance).max() <= 0.1


@pytest.mark.parametrize("factor", [0.5, 1.5])
def test_a_lag_wrong_by_half_stays_stable_within_a_metre(factor):
    for deck in (straight_deck(5.0), circling_deck(5.0, 25.0)):
        flight = chase(deck, LagVehicle(0.6), 40.0, told_tau=0.6 * factor)
        late = flight.after(20.0, flight.distance)
        assert late.max() <= 1.0
        # not growing: the last 10 s no worse than the 10 s before
        assert late[len(late) // 2 :].max() <= late[: len(late) // 2].max() + 0.02


def test_noisy_odometry_without_acceleration_neither_moves_the_uav_nor_shakes_the_command():
    """Odometry velocity noise of 0.05 m/s and no acceleration at 50 Hz: the follow distance is
    the noise-free one within 0.1 m, and the command changes by at most 1.5 times the
    acceleration bound times the tick (it is at most 1 times it by construction)."""
    deck = circling_deck(4.0, 25.0)
    clean = chase(deck, LagVehicle(0.3), 30.0, rate=50.0)
    noisy = chase(deck, LagVehicle(0.3), 30.0, rate=50.0, acceleration=False, velocity_noise=0.05)
    difference = noisy.after(10.0, noisy.distance) - clean.after(10.0, clean.distance)
    assert np.abs(difference).max() <= 0.1
    velocity = np.array([c.velocity for c in noisy.commands])
    change = np.linalg.norm(np.diff(velocity[:, :2], axis=0), axis=1) * 50.0
    assert change.max() <= 1.5 * T650_LIMITS.max_horizontal_acceleration
    # and in the steady follow, far less: the noise does not reach the command
    assert change[len(change) // 2 :].max() <= 0.5 * T650_LIMITS.max_horizontal_acceleration


def test_the_papers_loop_stays_available_and_oscillates_on_a_lagging_vehicle():
    """``start = "measured"``: the MPC from the measured state, no model of the response (for a
    vehicle that tracks the plan itself); on a 0.6 s lag it falls metres behind."""
    flight = chase(
        straight_deck(2.0), LagVehicle(0.6), 30.0, tracking=TrackingConfig(start="measured")
    )
    assert np.abs(flight.after(20.0, flight.gap)).max() > 2.0


def test_the_plan_restarts_from_the_vehicle_when_it_deviates():
    autopilot = Autopilot(AutopilotConfig(vehicle=T650_LIMITS))
    state = np.zeros(12)
    state[S.Z] = 3.0
    tracker = autopilot.tracker
    start = tracker.start_state(0.0, state, None)
    np.testing.assert_array_equal(start, state)
    result = autopilot.mpc.solve(start, np.tile(start, (100, 1)))
    tracker.keep(0.0, start, result)
    pushed = state.copy()
    pushed[S.VX] = 0.3  # noise-sized: the plan goes on
    assert tracker.start_state(0.05, pushed, None)[S.VX] == pytest.approx(0.0, abs=1e-6)
    pushed[S.X] = 1.5  # beyond reset_position: restart, acceleration from the last command
    restarted = tracker.start_state(0.05, pushed, np.array([1.3, 0.0, 0.0]))
    assert restarted[S.X] == 1.5 and tracker.restarts == 1
    lag = T650_LIMITS.vertical_response_time  # horizontal_response_time None: the vertical's
    assert restarted[S.AX] == pytest.approx((1.3 - 0.3) / lag)


def test_only_the_axis_group_that_deviated_restarts():
    """A vertical deviation beyond reset_height restarts the height from the vehicle; the
    horizontal plane and the heading go on from the plan."""
    autopilot = Autopilot(AutopilotConfig(vehicle=T650_LIMITS))
    state = np.zeros(12)
    state[[S.Z, S.VX]] = 3.0, 2.0
    tracker = autopilot.tracker
    start = tracker.start_state(0.0, state, None)
    reference = np.tile(start, (100, 1))
    reference[:, S.X] = 2.0 * (0.01 * np.arange(1, 101))  # flying on at 2 m/s
    tracker.keep(0.0, start, autopilot.mpc.solve(start, reference))
    planned = tracker.start_state(0.05, state, None)
    sunk = planned.copy()
    sunk[S.Z] -= 0.4
    sunk[S.X] += 0.2  # a horizontal error within reset_position
    restarted = tracker.start_state(0.05, sunk, None)
    assert restarted[S.Z] == sunk[S.Z] and tracker.restarts == 1
    assert restarted[S.X] == planned[S.X]  # the plan's, not the vehicle's


def test_the_limiter_holds_both_bounds_from_any_previous_command():
    limiter = CommandLimiter(T650_LIMITS, constraint_set("fast").heading, 0.05)
    first, _ = limiter.limit(0.0, np.array([20.0, 20.0, -9.0]), 5.0, np.zeros(3), 0.0)
    np.testing.assert_allclose(np.hypot(*first[:2]), 4.0 * 0.05)
    assert first[2] == pytest.approx(-2.0 * 0.05)
    second, rate = limiter.limit(0.1, np.array([0.0, 8.0, 0.0]), -5.0, np.zeros(3), 0.0)
    assert np.hypot(*(second - first)[:2]) <= 4.0 * 0.1 + 1e-12 and limiter.limited == 2
    assert rate == pytest.approx(2.0 * 0.05 - 2.0 * 0.1)  # the heading acceleration bound


# ---------------------------------------------------------------------------------------------
# The property test: no command beyond the vehicle's limits, in any mode.

TICK = 0.05


def _deck(t: float, speed: float, turn: float, heading: float) -> tuple[float, ...]:
    """A deck at ``speed`` [m/s] turning at ``turn`` [rad/s] from ``heading`` [rad]."""
    if abs(turn) < 1e-6:
        return speed * math.cos(heading) * t, speed * math.sin(heading) * t, heading
    angle = heading + turn * t
    radius = speed / turn
    return (
        radius * (math.sin(angle) - math.sin(heading)),
        -radius * (math.cos(angle) - math.cos(heading)),
        angle,
    )


def _bounds_hold(previous, command, elapsed: float) -> None:
    v, limits, slack = command.velocity, T650_LIMITS, 1e-9
    heading = constraint_set("fast").heading
    assert math.hypot(v[0], v[1]) <= limits.max_horizontal_speed + slack
    assert abs(v[2]) <= limits.max_vertical_speed + slack
    assert abs(command.heading_rate) <= heading.speed + slack
    if previous is not None:
        change = v - previous.velocity
        rate_change = command.heading_rate - previous.heading_rate
        assert math.hypot(*change[:2]) <= limits.max_horizontal_acceleration * elapsed + slack
        assert abs(change[2]) <= limits.max_vertical_acceleration * elapsed + slack
        assert abs(rate_change) <= heading.acceleration * elapsed + slack


def _raise(error: Exception):
    """A stand-in for a solver or a filter that fails."""

    def fail(*args: object, **kwargs: object) -> None:
        raise error

    return fail


@settings(max_examples=40, deadline=None)
@given(
    st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.floats(0.5, 12)),  # UAV position
    st.tuples(st.floats(-12, 12), st.floats(-12, 12), st.floats(-6, 6)),  # velocity (may exceed)
    st.tuples(st.floats(-8, 8), st.floats(-8, 8), st.floats(-5, 5)),  # acceleration
    st.tuples(st.floats(0.0, 6.0), st.floats(-0.5, 0.5), st.floats(-3.1, 3.1)),  # deck motion
    st.sampled_from(["plan", "measured"]),
    st.floats(0.0, 0.8),  # the vehicle's response time
    st.dictionaries(
        st.integers(0, 79),
        st.sampled_from(["mpc", "predictor", "land", "abort", "blind"]),
        max_size=8,
    ),
    st.booleans(),  # odometry with acceleration
    st.one_of(st.none(), st.integers(0, 30)),  # a landing request's tick
)
def test_no_command_beyond_the_vehicles_limits_in_any_mode(
    position, velocity, acceleration, motion, start, lag, events, with_acceleration, land_at
):
    """Random UAV states (velocities beyond the bounds too), decks, failures of the MPC and the
    predictor, landing and abort requests, marker dropouts: every command keeps the speed
    bounds, and each change from the previous command keeps the acceleration bounds."""
    limits = T650_LIMITS.model_copy(update={"horizontal_response_time": lag})
    config = AutopilotConfig(vehicle=limits, tracking=TrackingConfig(start=start))
    autopilot = Autopilot(config)
    speed, turn, heading = motion
    state = np.zeros(12)
    state[[S.X, S.Y, S.Z]] = position
    state[[S.VX, S.VY, S.VZ]] = velocity
    state[[S.AX, S.AY, S.AZ]] = acceleration if with_acceleration else (0.0, 0.0, 0.0)
    solve, update = autopilot.mpc.solve, autopilot.predictor.update
    previous = None
    blind_until = -1  # a dropout of 0.75 s: the marker is lost (SEARCH, or ABORT if landing)
    for k in range(80):
        t = k * TICK
        event = events.get(k)
        if event == "blind":
            blind_until = k + 15
        autopilot.mpc.solve = solve  # type: ignore[method-assign]
        if event == "mpc":
            autopilot.mpc.solve = _raise(InputError("injected"))  # type: ignore[method-assign]
        if event == "land" or k == land_at:
            autopilot.request_landing()
        elif event == "abort":
            autopilot.abort()
        measurements: list = []
        if k > blind_until:
            x, y, h = _deck(t, speed, turn, heading)
            measurements.append(PoseMeasurement(t, x, y, 0.0, math.remainder(h, math.tau)))
            measurements.append(RangefinderMeasurement(t, max(state[S.Z] - 0.2, 0.0)))
        if event == "predictor":
            autopilot.predictor.update = _raise(FloatingPointError("injected"))  # type: ignore
        command = autopilot.tick(t, state, measurements)
        autopilot.predictor.update = update  # type: ignore[method-assign]
        hypothesis_event(f"mode {command.mode}" + (" (braking)" if command.braking else ""))
        _bounds_hold(previous, command, TICK)
        previous = command
        # the UAV half follows its command (a vehicle that lags), so states stay varied
        state[[S.VX, S.VY, S.VZ]] += 0.5 * (command.velocity - state[[S.VX, S.VY, S.VZ]])
        state[[S.X, S.Y, S.Z]] += TICK * state[[S.VX, S.VY, S.VZ]]
        state[S.Z] = max(state[S.Z], 0.3)
        state[S.HEADING] += TICK * command.heading_rate
