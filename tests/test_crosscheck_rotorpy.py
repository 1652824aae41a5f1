"""The cross-check on rotorpy (curvitrack.sim.rotorpy_vehicle): our T650-class numbers in
rotorpy's terms, what the autopilot is told of it, and rotorpy's plant and SE3Control behind our
vehicle protocol in its two reference modes (hover, a velocity step, the measured response, the
integrated velocity reference, a full-state reference, the frames, bad input), and the autopilot
flying it: following and landing with the velocity reference, the drag offset of the full-state
one.

The vehicle tests need rotorpy (``pip install 'curvitrack[crosscheck]'``): they skip without it,
or fail when the environment variable CI is set (CI installs the extra, so a missing rotorpy
is a broken install, not a reason to pass; tests/conftest.py does the same for the real data).
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from conftest import in_ci
from curvitrack.control.mission_config import check_feasible, stopping_distance
from curvitrack.control.plan import PlanSample
from curvitrack.control.uav_model import UavState as S
from curvitrack.errors import InputError
from curvitrack.sim.chase_config import ChaseConfig, vehicle_limits
from curvitrack.sim.quadrotor_config import QuadrotorConfig, UAVSimConfig
from curvitrack.sim.rotorpy_config import ROTORPY_GRAVITY, RotorpyConfig, rotorpy_parameters
from curvitrack.sim.rotorpy_vehicle import INSTALL_HINT, RotorpyVehicle
from curvitrack.sim.vehicle import VehicleStart

#: the autopilot's command period in the chase [s] (control_rate 20 Hz)
TICK = 0.05
#: the mode that tracks the plan's full state (the default integrates the velocity command)
FULL_STATE = RotorpyConfig(reference="full-state")


def require_rotorpy() -> None:
    """Skip without rotorpy; fail instead under CI (module docstring)."""
    if in_ci():
        try:
            import rotorpy  # noqa: F401
        except ImportError as error:
            pytest.fail(f"CI: rotorpy is not installed ({error}): {INSTALL_HINT}")
    else:
        pytest.importorskip("rotorpy", reason=f"rotorpy is not installed: {INSTALL_HINT}")


@pytest.fixture
def rotorpy() -> None:
    require_rotorpy()


def fly(vehicle: RotorpyVehicle, until: float, command) -> list[np.ndarray]:
    """Command ``command(t)`` -> (velocity, heading_rate, reference) every TICK until ``until``;
    the (12,) state after each tick."""
    states = []
    t = vehicle.time
    while t < until - 1e-9:
        velocity, rate, reference = command(t)
        vehicle.command(t, velocity, rate, reference)
        t = round(t + TICK, 9)
        vehicle.advance(t)
        states.append(vehicle.mpc_state())
    return states


# ----------------------------------------------------------------- the parameter set (no rotorpy)
def test_rotorpys_constants_are_our_thrust_torque_and_drag():
    q, config = QuadrotorConfig(), RotorpyConfig()
    p = rotorpy_parameters()
    w_max = config.max_rotor_speed
    assert p.k_eta * w_max**2 == pytest.approx(q.max_motor_thrust)  # full speed: our max thrust
    assert p.k_m / p.k_eta == pytest.approx(q.yaw_moment_coefficient)  # torque per thrust
    assert 4 * p.k_eta * p.hover_rotor_speed**2 == pytest.approx(q.mass * ROTORPY_GRAVITY)
    # the rotor drag of four rotors at hover speed is our linear drag
    assert 4 * p.hover_rotor_speed * p.k_d == pytest.approx(q.drag_xy)
    assert 4 * p.hover_rotor_speed * p.k_z == pytest.approx(q.drag_z)
    assert p.mass == q.mass == 3.6 and p.tau_m == q.motor_time_constant
    np.testing.assert_allclose(np.linalg.norm(p.rotor_positions, axis=1), q.arm_length)
    # our X layout: rotor 1 front-left, 2 rear-left, 3 rear-right, 4 front-right
    np.testing.assert_array_equal(np.sign(p.rotor_positions[:, :2]), [[1, 1], [-1, 1], [-1, -1],
                                                                      [1, -1]])  # fmt: skip
    params = p.quad_params()
    assert params["rotor_speed_max"] == w_max and params["c_Dx"] == params["k_h"] == 0.0


def test_the_gains_are_our_controllers():
    uav = UAVSimConfig(controller={"kp_xy": 1.5, "kv_z": 4.0, "kr_xy": 5.0, "rate_gain_xy": 12.0})
    p = rotorpy_parameters(uav)
    np.testing.assert_array_equal(p.position_gains, [1.5, 1.5, uav.controller.kp_z])
    np.testing.assert_array_equal(p.velocity_gains, [uav.controller.kv_xy] * 2 + [4.0])
    c = uav.controller
    np.testing.assert_array_equal(p.attitude_gains, [60.0, 60.0, c.kr_z * c.rate_gain_z])
    np.testing.assert_array_equal(p.attitude_damping, [12.0, 12.0, c.rate_gain_z])


def test_the_autopilot_is_told_each_modes_response_and_can_land():
    told = RotorpyConfig()
    velocity = vehicle_limits(ChaseConfig(vehicle_interface="rotorpy"))
    assert velocity.horizontal_response_time == told.horizontal_response_time
    assert velocity.vertical_response_time == told.vertical_response_time
    assert velocity.command_delay == told.command_delay
    full = vehicle_limits(ChaseConfig(vehicle_interface="rotorpy", rotorpy=FULL_STATE))
    assert full.horizontal_response_time == 0.0 and full.command_delay == 0.0
    assert full.vertical_response_time == 1.0 / UAVSimConfig().controller.kv_z
    # the landing's committed descent can still be stopped: the mission is feasible
    mission = ChaseConfig().mission
    for limits in (velocity, full):
        check_feasible(mission, limits)
        assert stopping_distance(mission.final_descent_speed, limits) < mission.final_commit_height


def test_without_rotorpy_the_vehicle_says_how_to_install_it(monkeypatch):
    for name in [m for m in sys.modules if m == "rotorpy" or m.startswith("rotorpy.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "rotorpy", None)  # import rotorpy raises ImportError
    with pytest.raises(InputError, match=r"pip install 'curvitrack\[crosscheck\]'"):
        RotorpyVehicle()


def test_missing_rotorpy_skips_locally_and_fails_in_ci(monkeypatch):
    monkeypatch.setitem(sys.modules, "rotorpy", None)
    monkeypatch.setenv("CI", "")
    with pytest.raises(pytest.skip.Exception):
        require_rotorpy()
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI: rotorpy is not installed"):
        require_rotorpy()


# ----------------------------------------------------------------- the vehicle (rotorpy)
def test_it_hovers_where_it_starts(rotorpy):
    vehicle = RotorpyVehicle(start=VehicleStart.at(position=(1.0, 2.0, 5.0), heading=2.5))
    vehicle.advance(3.0)
    assert vehicle.time == 3.0
    np.testing.assert_allclose(vehicle.position, [1.0, 2.0, 5.0], atol=1e-3)
    np.testing.assert_allclose(vehicle.velocity, 0.0, atol=1e-3)
    np.testing.assert_allclose(vehicle.rotor_speeds, vehicle.parameters.hover_rotor_speed)
    state = vehicle.mpc_state()
    assert state[S.HEADING] == pytest.approx(2.5)
    np.testing.assert_allclose(vehicle.rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-6)  # level


@pytest.mark.parametrize("axis", [0, 2])
def test_the_velocity_mode_follows_a_velocity_step_without_steady_error(rotorpy, axis):
    vehicle = RotorpyVehicle(start=VehicleStart.at(position=(0.0, 0.0, 10.0)))
    step = np.zeros(3)
    step[axis] = 1.0
    states = np.array(fly(vehicle, 6.0, lambda t: (step, 0.0, None)))
    speed = states[:, [S.VX, S.VY, S.VZ][axis]]
    times = TICK * np.arange(1, len(states) + 1)
    assert times[np.argmax(speed >= 1.0 - math.exp(-1.0))] <= 0.5  # a fast response
    # no large overshoot (the position loop on the integrated command: (kd s + kp) / (s^2 +
    # kd s + kp) has a zero, so it overshoots by ~20 % horizontally and ~10 % vertically)
    assert speed.max() < 1.3
    assert speed[-1] == pytest.approx(1.0, abs=0.01)  # and it holds the commanded velocity
    assert np.mean(speed[times > 5.0]) == pytest.approx(1.0, abs=0.005)
    # the reference position is the integral of the command; without an integral term the
    # vehicle lags it by the drag over the position gain, drag * v / (m kp) (in the chase the
    # autopilot's feedback on that lag moves the reference on until it is gone)
    q, p = QuadrotorConfig(), vehicle.parameters
    lag = (q.drag_z if axis == 2 else q.drag_xy) / (q.mass * p.position_gains[axis])
    start = (0.0, 0.0, 10.0)[axis]
    assert vehicle.position[axis] - start == pytest.approx(vehicle.time - lag, abs=0.01)
    others = [i for i in range(3) if i != axis]
    np.testing.assert_allclose(vehicle.velocity[others], 0.0, atol=0.02)


def test_the_told_response_is_the_fit_of_the_step_test(rotorpy):
    # RotorpyConfig's response times and delay are identify_vehicle's fit of the step test
    # (docs/simulator.md, "Cross-check on rotorpy"); y is x by symmetry, so it is not flown here
    from curvitrack.control.vehicle_identification import identify_vehicle
    from curvitrack.sim.step_test import RESPONSE_STEPS, fly_step_test

    steps = RESPONSE_STEPS.model_copy(update={"axes": ("x", "z")})
    log = fly_step_test(ChaseConfig(vehicle_interface="rotorpy"), test=steps)
    fit = identify_vehicle(log.t, log.command, log.velocity)
    x, z = fit.axes[0], fit.axes[2]
    assert x.usable and z.usable and x.r_squared > 0.98 and z.r_squared > 0.99
    told = RotorpyConfig()
    assert x.response_time == pytest.approx(told.horizontal_response_time, rel=0.02)
    assert z.response_time == pytest.approx(told.vertical_response_time, rel=0.02)
    assert fit.command_delay == x.delay == pytest.approx(told.command_delay, rel=0.02)
    assert z.delay < x.delay  # the horizontal delay is the time to tilt


def test_the_frames_are_ours(rotorpy):
    # a command north (+y) tilts body z toward +y; a positive heading rate turns CCW (ENU, FLU)
    vehicle = RotorpyVehicle(start=VehicleStart.at(position=(0.0, 0.0, 10.0)))
    fly(vehicle, 0.3, lambda t: ((0.0, 2.0, 0.0), 0.2, None))
    assert vehicle.rotation[1, 2] > 0.05 and vehicle.velocity[1] > 0.1
    state = vehicle.mpc_state()
    assert state[S.HEADING] > 0.0 and state[S.HEADING_RATE] > 0.0


def circle(t: float, radius: float = 10.0, speed: float = 3.0) -> PlanSample:
    """A climbing counter-clockwise circle with the heading along the path (a full state)."""
    rate = speed / radius
    a = rate * t
    return PlanSample(
        t=t,
        position=np.array([radius * math.sin(a), radius * (1 - math.cos(a)), 5.0 + 0.2 * t]),
        velocity=np.array([speed * math.cos(a), speed * math.sin(a), 0.2]),
        acceleration=np.array([-speed * rate * math.sin(a), speed * rate * math.cos(a), 0.0]),
        heading=a,
        heading_rate=rate,
    )


def test_a_full_state_reference_is_tracked_between_commands(rotorpy):
    start = circle(0.0)
    vehicle = RotorpyVehicle(
        config=FULL_STATE, start=VehicleStart.at(position=start.position, velocity=start.velocity)
    )
    states = np.array(fly(vehicle, 2.0 * math.pi * 10.0 / 3.0, lambda t: ((0, 0, 0), 0, circle(t))))
    times = TICK * np.arange(1, len(states) + 1)
    truth = [circle(t) for t in times]
    position = states[:, [S.X, S.Y, S.Z]]
    error = np.linalg.norm(position - [s.position for s in truth], axis=1)
    velocity = np.linalg.norm(states[:, [S.VX, S.VY, S.VZ]] - [s.velocity for s in truth],
                              axis=1)  # fmt: skip
    settled = times > 3.0
    # SE3Control has no integral term: the drag (0.6 N s/m) at 3 m/s leaves a steady lag of
    # about drag * speed / (m kp_xy) = 0.25 m behind the reference; on the 10 m circle the
    # velocity's direction then lags by that angle, speed * 0.25 m / 10 m = 0.075 m/s
    assert error[settled].max() < 0.3
    assert velocity[settled].max() < 0.1
    heading = states[:, S.HEADING] - [s.heading for s in truth]
    assert np.abs(heading).max() < 0.05  # the start: the heading rate from rest
    assert np.abs(heading[settled]).max() < 0.02  # continuous over the full turn (2 pi)
    assert states[-1, S.HEADING] == pytest.approx(2.0 * math.pi, abs=0.02)
    np.testing.assert_allclose(states[settled][:, S.HEADING_RATE], 0.3, atol=0.01)


def test_between_commands_the_full_state_reference_is_extrapolated(rotorpy):
    vehicle = RotorpyVehicle(config=FULL_STATE)
    sample = PlanSample(1.0, np.array([1.0, 2.0, 3.0]), np.array([1.0, 0.0, -1.0]),
                        np.array([0.0, 2.0, 0.0]), 0.5, 0.1)  # fmt: skip
    vehicle.command(0.9, (0.0, 0.0, 0.0), 0.0, sample)
    later = vehicle.reference(1.5)
    np.testing.assert_allclose(later.position, [1.5, 2.25, 2.5])
    np.testing.assert_allclose(later.velocity, [1.0, 1.0, -1.0])
    np.testing.assert_allclose(later.acceleration, [0.0, 2.0, 0.0])
    assert later.heading == pytest.approx(0.55) and later.heading_rate == 0.1
    # a command without a plan integrates its velocity from where the reference is
    vehicle.command(1.5, (0.0, 3.0, 0.0), -0.2)
    braking = vehicle.reference(2.0)
    np.testing.assert_allclose(braking.position, [1.5, 3.75, 2.5])
    np.testing.assert_allclose(braking.acceleration, 0.0)
    assert braking.heading == pytest.approx(0.45)


def test_the_velocity_reference_integrates_the_command_from_where_the_vehicle_is(rotorpy):
    vehicle = RotorpyVehicle(
        start=VehicleStart.at(position=(0.0, 0.0, 10.0), velocity=(1.0, 0.0, 0.0))
    )
    vehicle.advance(1.0)  # no command yet: it holds its start, moving at 1 m/s
    here, heading = vehicle.position, vehicle.mpc_state()[S.HEADING]
    plan = PlanSample(1.0, np.array([50.0, 0.0, 3.0]), np.array([0.0, 5.0, 0.0]), np.ones(3),
                      1.0, 0.5)  # fmt: skip
    vehicle.command(1.0, (0.0, 2.0, -1.0), 0.2, plan)  # the plan's sample is not flown
    later = vehicle.reference(1.5)
    np.testing.assert_allclose(later.position, here + np.array([0.0, 1.0, -0.5]))
    np.testing.assert_allclose(later.velocity, [0.0, 2.0, -1.0])
    np.testing.assert_allclose(later.acceleration, 0.0)
    assert later.heading == pytest.approx(heading + 0.1) and later.heading_rate == 0.2
    vehicle.advance(1.5)
    vehicle.command(1.5, (1.0, 0.0, 0.0), 0.0)  # the next integrates on from the reference
    np.testing.assert_allclose(vehicle.reference(2.0).position, here + np.array([0.5, 1.0, -0.5]))


def test_bad_input_is_an_error_naming_it(rotorpy):
    with pytest.raises(InputError, match=r"start\.position"):
        RotorpyVehicle(start=VehicleStart.at(position=(0.0, math.nan, 0.0)))
    vehicle = RotorpyVehicle()
    with pytest.raises(InputError, match=r"velocity\[2\]"):
        vehicle.command(0.0, (0.0, 0.0, math.inf), 0.0)
    with pytest.raises(InputError, match="shape"):
        vehicle.command(0.0, (0.0, 0.0), 0.0)
    bad = PlanSample(0.0, np.zeros(3), np.array([0.0, math.nan, 0.0]), np.zeros(3), 0.0, 0.0)
    with pytest.raises(InputError, match=r"reference.velocity\[1\]"):
        vehicle.command(0.0, (0.0, 0.0, 0.0), 0.0, bad)
    vehicle.command(1.0, (0.0, 0.0, 0.0), 0.0)
    with pytest.raises(InputError, match="before the previous"):
        vehicle.command(0.5, (0.0, 0.0, 0.0), 0.0)
    vehicle.advance(0.1)
    with pytest.raises(InputError, match="before the simulated time"):
        vehicle.advance(0.05)


# ----------------------------------------------------------------- the closed loop on rotorpy
def chase_on_rotorpy(scenario: str = "straight", **fields):
    from curvitrack.sim.closed_loop import run_chase

    config = ChaseConfig(vehicle_interface="rotorpy", scenario=scenario, speed=3.0, **fields)
    return config, run_chase(config, "curvitrack", seed=0)


def following(r, until: float) -> np.ndarray:
    """The ticks of ``r`` after 5 s (the deck acquired) and before ``until`` [s]."""
    return (r.t > 5.0) & (r.t < until)


def test_the_autopilot_follows_and_lands_on_rotorpy(rotorpy):
    config, r = chase_on_rotorpy(landing_time=8.0, duration=30.0)
    assert not r.failures
    # the integrated velocity reference closes the drag's lag: on the deck, not 0.25 m behind
    assert np.median(r.distance[following(r, config.landing_time)]) < 0.05
    assert r.contact is not None and r.contact.kind == "touchdown" and r.success
    assert r.contact.offset < 0.1 * config.mission.success_radius
    assert 0.0 < -r.contact.vertical_speed < config.mission.final_descent_speed + 0.1


def test_the_autopilot_lands_on_rotorpy_in_the_triangles_turns(rotorpy):
    config, r = chase_on_rotorpy("triangle", landing_time=20.0, duration=40.0)
    assert not r.failures
    assert np.median(r.distance[following(r, config.landing_time)]) < 0.2
    assert r.contact is not None and r.contact.kind == "touchdown" and r.success
    assert r.contact.offset < config.mission.success_radius


def test_the_full_state_mode_keeps_the_drag_offset(rotorpy):
    # a finding, kept as a property: tracking the plan's full state with SE3Control, which has
    # no integral term, the UAV flies drag * v / (m kp_xy) behind the plan, and the autopilot's
    # feedback on that deviation is in the velocity command, which this mode does not fly
    config, r = chase_on_rotorpy(rotorpy=FULL_STATE, duration=8.0)
    settled = r.t > 3.0
    assert r.contact is None and not r.failures
    assert set(r.mode[int(np.argmax(settled)) :]) == {"follow"}
    q, gain = config.uav.quadrotor, config.uav.controller.kp_xy
    offset = q.drag_xy * config.speed / (q.mass * gain)  # 0.6 * 3 / (3.6 * 2) = 0.25 m
    assert np.median(r.distance[settled]) == pytest.approx(offset, abs=0.02)
    height = r.uav[settled, 2] - r.deck[settled, 2] - config.mission.gear_height
    np.testing.assert_allclose(height, config.mission.follow_height, atol=0.3)
