"""The simulated vehicle interfaces (mrs, velocity-lag, px4-velocity), the odometry noise and the
step-test log (docs/simulator.md, "Vehicle interfaces")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from curvitrack.configbase import build_config
from curvitrack.control.uav_model import ACCELERATION, POSITION, VELOCITY
from curvitrack.errors import InputError
from curvitrack.io.velocity_log import VELOCITY_LOG_COLUMNS, read_velocity_log
from curvitrack.sim.chase_config import ChaseConfig, vehicle_limits
from curvitrack.sim.chase_world import ChaseWorld
from curvitrack.sim.closed_loop import run_chase
from curvitrack.sim.odometry import OdometryConfig, OdometryNoise
from curvitrack.sim.px4_velocity import Px4VelocityVehicle
from curvitrack.sim.step_test import (
    StepTestConfig,
    fly_step_test,
    measure_response_times,
    write_step_test_csv,
)
from curvitrack.sim.uav_kernels import LOOP_INTEGRAL
from curvitrack.sim.uav_simulator import UAVSimulator
from curvitrack.sim.vehicle import VehicleStart
from curvitrack.sim.vehicle_config import Px4VelocityConfig, VelocityLagConfig
from curvitrack.sim.vehicles import make_vehicle
from curvitrack.sim.velocity_lag import VelocityLagVehicle

G = 9.80665
#: the interfaces of this file (rotorpy's cross-check: tests/test_crosscheck_rotorpy.py)
INTERFACES = ("mrs", "velocity-lag", "px4-velocity")
LAG = VelocityLagConfig(
    horizontal_time_constant=0.4, vertical_time_constant=0.2, heading_time_constant=0.3, delay=0.15
)


def lag_response(t: np.ndarray, amplitude: float, tau: float, delay: float):
    """Velocity, position and acceleration of a lag at rest stepped to ``amplitude`` at 0."""
    s = np.clip(t - delay, 0.0, None)
    e = np.exp(-s / tau)
    return amplitude * (1 - e), amplitude * (s - tau * (1 - e)), amplitude * e / tau * (s > 0)


# ----------------------------------------------------------------- velocity-lag
def test_the_velocity_lag_step_response_is_the_exact_first_order_lag_behind_the_delay():
    uav = VelocityLagVehicle(LAG, G, VehicleStart.at((1.0, 2.0, 3.0)))
    command = np.array([2.0, -1.0, 0.5])
    uav.command(0.0, command, 0.4)
    taus = np.array([0.4, 0.4, 0.2])
    times = np.arange(0.01, 2.0, 0.0137)
    for t in times:
        uav.advance(t)
        for k in range(3):
            v, p, a = lag_response(np.array([t]), command[k], taus[k], LAG.delay)
            assert uav.velocity[k] == pytest.approx(v[0], abs=1e-12)
            assert uav.position[k] == pytest.approx((1.0, 2.0, 3.0)[k] + p[0], abs=1e-12)
            assert uav.acceleration[k] == pytest.approx(a[0], abs=1e-12)
        state = uav.mpc_state()
        np.testing.assert_array_equal(state[VELOCITY[:3]], uav.velocity)
        np.testing.assert_array_equal(state[ACCELERATION[:3]], uav.acceleration)  # reported
        if t < LAG.delay:  # nothing moves before the delay has passed
            assert np.all(uav.velocity == 0.0) and state[VELOCITY[3]] == 0.0
    rate, _, _ = lag_response(times[-1:], 0.4, 0.3, LAG.delay)
    assert uav.mpc_state()[VELOCITY[3]] == pytest.approx(rate[0], abs=1e-12)


def test_the_velocity_lag_command_in_force_is_the_latest_issued_a_delay_earlier():
    # commands inside one advance take effect at their own time + delay: one long advance equals
    # many short ones
    def flown(step: float) -> np.ndarray:
        uav = VelocityLagVehicle(LAG, G)
        t = 0.0
        for k, target in enumerate(([1.0, 0.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, -1.0])):
            uav.command(0.05 * k, target, 0.1 * k)
        while t < 1.0 - 1e-12:
            t = min(1.0, t + step)
            uav.advance(t)
        return uav.mpc_state()

    np.testing.assert_allclose(flown(1.0), flown(0.001), atol=1e-12)
    uav = VelocityLagVehicle(LAG, G)
    uav.command(0.0, [1.0, 0.0, 0.0], 0.0)
    uav.command(0.1, [0.0, 0.0, 0.0], 0.0)  # cancels the first from 0.25 s on
    uav.advance(0.25)
    moved, _, _ = lag_response(np.array([0.25]), 1.0, 0.4, LAG.delay)
    assert uav.velocity[0] == pytest.approx(moved[0], abs=1e-12)
    uav.advance(0.6)
    assert uav.velocity[0] == pytest.approx(moved[0] * math.exp(-0.35 / 0.4), abs=1e-12)


def test_the_velocity_lag_vehicle_tilts_like_a_multirotor_and_keeps_its_velocity_before_a_command():
    uav = VelocityLagVehicle(LAG, G, start=VehicleStart.at(heading=1.0, velocity=(3.0, 0.0, 0.0)))
    uav.advance(0.5)  # no command yet: steady flight
    np.testing.assert_array_equal(uav.velocity, [3.0, 0.0, 0.0])
    uav.command(0.5, (0.0, 2.0, 0.0), 0.0)
    uav.advance(0.8)
    thrust = uav.acceleration + np.array([0.0, 0.0, G])
    np.testing.assert_allclose(uav.rotation[:, 2], thrust / np.linalg.norm(thrust), atol=1e-12)
    heading = uav.mpc_state()[POSITION[3]]
    assert math.atan2(uav.rotation[1, 0], uav.rotation[0, 0]) == pytest.approx(heading)
    np.testing.assert_allclose(uav.rotation.T @ uav.rotation, np.eye(3), atol=1e-12)
    assert np.all(np.isfinite(uav.body_rates)) and np.linalg.norm(uav.body_rates) > 0.0


def test_the_velocity_lag_vehicle_rejects_bad_commands():
    uav = VelocityLagVehicle(LAG, G)
    uav.command(1.0, (0.0, 0.0, 0.0), 0.0)
    with pytest.raises(InputError, match="before the previous"):
        uav.command(0.5, (0.0, 0.0, 0.0), 0.0)
    with pytest.raises(InputError, match="velocity"):
        uav.command(2.0, (math.nan, 0.0, 0.0), 0.0)
    uav.advance(1.0)
    with pytest.raises(InputError, match="before the simulated time"):
        uav.advance(0.5)


# ----------------------------------------------------------------- px4-velocity
def fly_px4(command, duration: float, config: Px4VelocityConfig | None = None, dt: float = 0.02):
    uav = Px4VelocityVehicle(config, start=VehicleStart.at(position=(0.0, 0.0, 50.0)))
    t, rows = 0.0, []
    while t < duration - 1e-9:
        uav.command(t, command(t), 0.0)
        t += dt
        uav.advance(t)
        rows.append((t, *uav.velocity, math.degrees(math.acos(min(1.0, uav.rotation[2, 2])))))
    return np.array(rows)


def equivalent_lag(t, response, amplitude: float, start: float) -> float:
    """The least-squares tau of amplitude (1 - exp(-(t - start) / tau)) to a step response."""
    after = t >= start

    def error(tau: float) -> float:
        model = amplitude * (1.0 - np.exp(-(t[after] - start) / tau))
        return float(np.sum((model - response[after]) ** 2))

    return float(minimize_scalar(error, bounds=(0.01, 5.0), method="bounded").x)


def test_px4_reaches_the_commanded_velocity_without_steady_error():
    run = fly_px4(lambda t: (2.0, -1.0, 0.5), 15.0)
    np.testing.assert_allclose(run[-1, 1:4], [2.0, -1.0, 0.5], atol=0.01)


def test_px4_respects_the_tilt_limit():
    config = Px4VelocityConfig()
    run = fly_px4(lambda t: (12.0, 5.0, 0.0) if t < 4.0 else (-12.0, 0.0, 2.0), 8.0, dt=0.005)
    assert run[:, 4].max() <= config.tiltmax_air_deg + 0.5
    assert run[:, 4].max() > config.tiltmax_air_deg - 1.0  # the limit was reached


def test_px4_does_not_wind_up_its_integral_while_the_tilt_limit_cuts_the_thrust():
    uav = Px4VelocityVehicle(start=VehicleStart.at(position=(0.0, 0.0, 50.0)))
    uav.command(0.0, (12.0, 0.0, 0.0), 0.0)
    uav.advance(0.6)  # the tilt limit cuts the acceleration all along: the x error is > 6 m/s
    assert uav.velocity[0] < 6.0
    integral = uav.array[LOOP_INTEGRAL : LOOP_INTEGRAL + 3]
    assert abs(integral[0]) < 0.05  # K_I e t would be ~2.2 m/s^2 without the clamping
    uav.command(0.6, (2.0, 0.0, 0.0), 0.0)
    uav.advance(25.0)  # and the integral's slow mode settles
    assert uav.velocity[0] == pytest.approx(2.0, abs=0.02)


def test_px4_steps_are_roughly_first_order_with_the_documented_time_constant():
    config = Px4VelocityConfig()
    horizontal = fly_px4(lambda t: (1.0, 0.0, 0.0) if t >= 1.0 else (0.0, 0.0, 0.0), 6.0)
    vertical = fly_px4(lambda t: (0.0, 0.0, 1.0) if t >= 1.0 else (0.0, 0.0, 0.0), 6.0)
    t = horizontal[:, 0] - 0.02  # the velocity at the end of the step after the command
    tau_h = equivalent_lag(t, horizontal[:, 1], 1.0, 1.0)
    tau_v = equivalent_lag(t, vertical[:, 3], 1.0, 1.0)
    assert tau_h == pytest.approx(config.horizontal_response_time, rel=0.1)
    assert tau_v == pytest.approx(config.vertical_response_time, rel=0.15)
    assert horizontal[:, 1].max() < 1.1  # no large overshoot: first order, roughly


def test_the_told_response_times_are_what_the_step_test_measures():
    # the defaults of MrsInterfaceConfig and Px4VelocityConfig stay true to their vehicles
    mrs = measure_response_times(ChaseConfig())
    assert mrs[0] == pytest.approx(ChaseConfig().mrs.horizontal_response_time, rel=0.02)
    px4 = measure_response_times(ChaseConfig(vehicle_interface="px4-velocity"))
    told = Px4VelocityConfig()
    assert px4[0] == pytest.approx(told.horizontal_response_time, rel=0.02)
    assert px4[1] == pytest.approx(told.vertical_response_time, rel=0.02)
    exact = VelocityLagConfig(horizontal_time_constant=0.4, vertical_time_constant=0.2)
    lag = measure_response_times(ChaseConfig(vehicle_interface="velocity-lag", velocity_lag=exact))
    np.testing.assert_allclose(lag, (0.4, 0.2), rtol=1e-4)  # the fit finds a true lag


def test_px4_clips_the_setpoint_to_its_velocity_limits():
    run = fly_px4(lambda t: (0.0, 0.0, -4.0), 8.0)
    assert run[-1, 3] == pytest.approx(-Px4VelocityConfig().z_vel_max_dn, abs=0.02)


# ----------------------------------------------------------------- mrs and the factory
def test_mrs_is_the_uav_simulator_unchanged():
    config = ChaseConfig()
    made = make_vehicle(config, (0.0, 0.0, 5.0), 0.3, (1.0, 0.0, 0.0))
    start = VehicleStart.at((0.0, 0.0, 5.0), 0.3, (1.0, 0.0, 0.0))
    plain = UAVSimulator(config.uav, config.mpc.constraints, start)
    assert type(made) is UAVSimulator
    for k in range(40):
        for uav in (made, plain):
            uav.command(0.05 * k, (2.0, 1.0, -0.5), 0.2)
            uav.advance(0.05 * (k + 1))
    np.testing.assert_array_equal(made.quadrotor.array, plain.quadrotor.array)
    np.testing.assert_array_equal(made.position, plain.quadrotor.position)
    assert isinstance(ChaseWorld(ChaseConfig(scenario="straight"), 0).uav, UAVSimulator)


def test_the_factory_makes_each_interface():
    kinds = {"mrs": UAVSimulator, "velocity-lag": VelocityLagVehicle}
    kinds["px4-velocity"] = Px4VelocityVehicle
    for name in INTERFACES:
        config = ChaseConfig(vehicle_interface=name)
        uav = make_vehicle(config, (1.0, 2.0, 3.0), 0.5, (0.0, 1.0, 0.0))
        assert type(uav) is kinds[name]
        np.testing.assert_allclose(uav.position, (1.0, 2.0, 3.0))
        np.testing.assert_allclose(uav.velocity, (0.0, 1.0, 0.0))
        assert uav.mpc_state()[POSITION[3]] == pytest.approx(0.5)


def test_chase_config_rejects_an_unknown_interface_readably():
    with pytest.raises(InputError, match=r"vehicle_interface.*'mrs', 'velocity-lag'"):
        build_config(ChaseConfig, {"vehicle_interface": "ardupilot"}, source="test")
    with pytest.raises(InputError, match="response_time_scale"):
        build_config(ChaseConfig, {"response_time_scale": 0.0}, source="test")


def test_the_autopilot_is_told_each_interfaces_response_times_scaled():
    mrs = vehicle_limits(ChaseConfig())
    config = ChaseConfig()
    assert mrs.vertical_response_time == pytest.approx(1.0 / config.uav.controller.kv_z)
    assert mrs.horizontal_response_time == config.mrs.horizontal_response_time
    assert mrs.command_delay == config.mrs.command_delay
    lag = vehicle_limits(ChaseConfig(vehicle_interface="velocity-lag", velocity_lag=LAG))
    assert (lag.horizontal_response_time, lag.vertical_response_time) == (0.4, 0.2)
    assert lag.command_delay == LAG.delay
    px4 = vehicle_limits(ChaseConfig(vehicle_interface="px4-velocity"))
    told = Px4VelocityConfig()
    assert px4.horizontal_response_time == told.horizontal_response_time
    assert px4.vertical_response_time == told.vertical_response_time
    assert px4.max_vertical_speed == Px4VelocityConfig().z_vel_max_dn  # PX4's descent limit
    slow = vehicle_limits(ChaseConfig(vehicle_interface="velocity-lag", velocity_lag=LAG,
                                      response_time_scale=1.5))  # fmt: skip
    assert slow.horizontal_response_time == pytest.approx(0.6)
    assert slow.vertical_response_time == pytest.approx(0.3)
    assert slow.command_delay == LAG.delay  # the delay is not scaled


@pytest.mark.parametrize("interface", INTERFACES)
def test_a_short_chase_flies_on_each_interface(interface):
    config = ChaseConfig(scenario="straight", duration=10.0, vehicle_interface=interface)
    run = run_chase(config, "curvitrack", seed=0)
    assert run.contact is None and len(run.t) == 201
    assert np.all(np.isfinite(run.uav)) and np.all(np.isfinite(run.distance))


# ----------------------------------------------------------------- odometry
def test_odometry_noise_has_the_configured_std_zero_mean_and_its_seeds_stream():
    config = OdometryConfig(velocity_std=0.2, position_std=0.05)
    state = np.arange(12.0)
    noise = OdometryNoise(config, seed=4)
    reports = np.array([noise.reported(state) for _ in range(20000)]) - state
    for block, std in ((POSITION[:3], 0.05), (VELOCITY[:3], 0.2)):
        np.testing.assert_allclose(reports[:, block].std(axis=0), std, rtol=0.03)
        np.testing.assert_allclose(reports[:, block].mean(axis=0), 0.0, atol=4 * std / 141)
    untouched = [POSITION[3], VELOCITY[3], *ACCELERATION]
    assert np.all(reports[:, untouched] == 0.0)
    again = OdometryNoise(config, seed=4)
    np.testing.assert_array_equal(again.reported(state) - state, reports[0])
    other = OdometryNoise(config, seed=5)
    assert not np.array_equal(other.reported(state) - state, reports[0])


def test_without_acceleration_the_odometry_reports_zero_accelerations():
    noise = OdometryNoise(OdometryConfig(acceleration_reported=False), seed=0)
    state = np.arange(1.0, 13.0)
    reported = noise.reported(state)
    assert np.all(reported[ACCELERATION] == 0.0)
    keep = np.setdiff1d(np.arange(12), ACCELERATION)
    np.testing.assert_array_equal(reported[keep], state[keep])


def test_the_world_reports_the_state_through_its_odometry():
    quiet = ChaseWorld(ChaseConfig(scenario="straight"), seed=1)
    assert quiet.odometry is None
    np.testing.assert_array_equal(quiet.estimated_uav_state(), quiet.uav.mpc_state())
    noisy = ChaseConfig(scenario="straight", odometry={"velocity_std": 0.1})
    world, twin = ChaseWorld(noisy, seed=1), ChaseWorld(noisy, seed=1)
    estimate = world.estimated_uav_state()
    np.testing.assert_array_equal(estimate, twin.estimated_uav_state())  # seeded
    difference = estimate - world.uav.mpc_state()
    assert np.all(difference[VELOCITY[:3]] != 0.0)
    assert np.all(np.delete(difference, VELOCITY[:3]) == 0.0)


# ----------------------------------------------------------------- the step test
def test_the_step_test_log_has_the_identification_columns_and_rising_times(tmp_path):
    test = StepTestConfig(amplitudes=(1.0, -2.0), hold=1.0, settle=0.5)
    config = ChaseConfig(vehicle_interface="velocity-lag", velocity_lag=LAG)
    log = fly_step_test(config, rate=40.0, test=test)
    assert len(log) == 20 + 3 * 2 * 2 * 40
    assert np.all(np.diff(log.t) > 0.0) and log.t[0] == 0.0
    np.testing.assert_allclose(np.diff(log.t), 1.0 / 40.0)
    # the x step from 0.5 s: the exact lag behind the delay, sampled before each command acts
    v, _, _ = lag_response(log.t[20:60] - 0.5, 1.0, 0.4, LAG.delay)
    np.testing.assert_allclose(log.velocity[20:60, 0], v, atol=1e-12)
    assert set(np.unique(log.command[:, 2])) == {-2.0, 0.0, 1.0}
    path = write_step_test_csv(log, tmp_path / "steps.csv")
    assert path.read_text().splitlines()[0] == ",".join(VELOCITY_LOG_COLUMNS)
    back = read_velocity_log(path)
    np.testing.assert_allclose(back.velocity, log.velocity, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(back.command, log.command)


def test_the_step_test_adds_the_odometry_noise_by_seed_and_checks_its_rate():
    config = ChaseConfig(vehicle_interface="velocity-lag", odometry={"velocity_std": 0.05})
    test = StepTestConfig(amplitudes=(1.0,), hold=0.5, axes=("z",))
    a, b = fly_step_test(config, seed=3, test=test), fly_step_test(config, seed=3, test=test)
    np.testing.assert_array_equal(a.velocity, b.velocity)
    assert not np.array_equal(a.velocity, fly_step_test(config, seed=4, test=test).velocity)
    with pytest.raises(InputError, match="rate"):
        fly_step_test(config, rate=1.0, test=test)
    with pytest.raises(InputError, match="rate"):
        fly_step_test(config, rate=math.nan)


# ----------------------------------------------------------------- the command line
def test_simulate_uav_flies_the_chosen_vehicle_interface(tmp_path):
    import json

    from curvitrack.cli import main

    argv = ["simulate", "--scenario", "triangle", "--speed", "1.2", "--duration", "3", "--quiet"]
    argv += ["--out", str(tmp_path / "run"), "--uav", "--vehicle-interface", "velocity-lag"]
    assert main([*argv, "--vehicle-tau", "0.3", "--odometry-noise", "0.05"]) == 0
    settings = json.loads((tmp_path / "run" / "run.json").read_text())
    assert settings["vehicle_interface"] == "velocity-lag"
    assert settings["velocity_lag"] == {"horizontal_time_constant": 0.3}
    assert settings["odometry"] == {"velocity_std": 0.05}
    assert settings["outcome"]["ticks"] == 61


def test_bad_vehicle_options_are_one_line_errors(tmp_path, capsys):
    from curvitrack.cli import main

    base = ["simulate", "--scenario", "triangle", "--speed", "1", "--duration", "2"]
    base += ["--out", str(tmp_path / "sim"), "--quiet"]
    cases = [
        (["--vehicle-interface", "px4-velocity"], "--vehicle-interface needs --uav"),
        (["--uav", "--vehicle-interface", "ardupilot"], "--vehicle-interface: unknown 'ardupilot'"),
        (["--uav", "--vehicle-tau", "0.3"], "give --vehicle-interface velocity-lag"),
        (["--uav", "--vehicle-interface", "velocity-lag", "--vehicle-tau", "0"],
         "--vehicle-tau must be > 0"),
        (["--uav", "--odometry-noise", "-0.1"], "--odometry-noise must be >= 0"),
        (["--uav", "--odometry-noise", "nan"], "--odometry-noise must be finite"),
    ]  # fmt: skip
    for extra, message in cases:
        assert main([*base, *extra]) == 2, extra
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    assert not (tmp_path / "sim").exists()  # refused before any work
    study = ["study", "chase", "--out", str(tmp_path / "study"), "--attempts", "1"]
    assert main([*study, "--vehicle-interface", "mrs", "--vehicle-tau", "0.3"]) == 2
    err = capsys.readouterr().err
    assert "give --vehicle-interface velocity-lag" in err and err.count("\n") == 1, err
    assert main([*study, "--vehicle-interface", "nope"]) == 2
    assert "--vehicle-interface: unknown 'nope'" in capsys.readouterr().err


def test_each_interface_gets_its_loop_the_mrs_vehicle_the_papers():
    """The simulated MRS vehicle flies the paper's loop (its tracker flies the plan itself), its
    command 0.2 s along the plan (the 0.05 s lookahead plus its identified 0.15 s delay); every
    other vehicle the default loop told its response."""
    from curvitrack.control.autopilot import Autopilot

    mrs = ChaseConfig().autopilot_config("curvitrack")
    assert mrs.tracking.start == "measured"
    step = Autopilot(mrs).mpc.config.command_lookahead_steps + round(
        mrs.vehicle.command_delay / mrs.mpc.dt_p
    )
    assert step == 20
    for name in ("velocity-lag", "px4-velocity"):
        config = ChaseConfig(vehicle_interface=name).autopilot_config("lkf12")
        assert config.tracking.start == "plan"
    chosen = ChaseConfig(tracking={"start": "plan"}).autopilot_config("curvitrack")
    assert chosen.tracking.start == "plan"
