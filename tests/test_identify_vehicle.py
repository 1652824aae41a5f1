"""identify-vehicle: the output-error fit of a first-order lag with delay recovers a vehicle's
response time and delay from a step log (CSV or bag), flags what it cannot fit, and prints the
[vehicle] lines of an autopilot config."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest
from tests.vehicles import T650_LIMITS

from curvitrack.cli import main
from curvitrack.control.vehicle_identification import identify_vehicle, simulate_response
from curvitrack.control.vehicle_identification_config import IdentificationConfig
from curvitrack.errors import InputError
from curvitrack.io.bags import BagWriter
from curvitrack.io.table import write_table
from curvitrack.io.velocity_log import VELOCITY_LOG_COLUMNS, read_bag_velocity_log

MICROSECONDS = 1_000_000


def lag_response(t_command, command, t_out, tau, delay):
    """The exact velocity at ``t_out`` [s] of dv/dt = (c(t - d) - v) / tau, c held between its
    stamps ``t_command`` (the first held before them), starting at rest on the first command:
    integrated between the events (a sample, a delayed command change) in whole microseconds,
    independent of the fit's discretisation."""
    stamps = np.round(np.asarray(t_command) * MICROSECONDS).astype(np.int64)
    samples = np.round(np.asarray(t_out) * MICROSECONDS).astype(np.int64)
    shift = round(delay * MICROSECONDS)
    events = np.union1d(samples, stamps + shift)
    events = events[events <= samples[-1]]
    in_force = np.clip(np.searchsorted(stamps, events - shift, side="right") - 1, 0, None)
    v = command[0].astype(float).copy()
    out = {}
    for k, event in enumerate(events):
        if k > 0:
            blend = math.exp(-(event - events[k - 1]) / MICROSECONDS / tau)
            v = command[in_force[k - 1]] + (v - command[in_force[k - 1]]) * blend
        out[int(event)] = v.copy()
    return np.array([out[int(s)] for s in samples])


def staircase(t, seed, amplitude=(1.5, 1.0, 0.8), hold=(1.0, 3.0)):
    """(N, 3) piecewise-constant command [m/s]: a random level per axis held 1-3 s, a step test."""
    rng = np.random.default_rng(seed)
    command = np.zeros((len(t), 3))
    for axis in range(3):
        start = 0.5
        while start < t[-1]:
            level = rng.uniform(-1.0, 1.0) * amplitude[axis]
            command[t >= start, axis] = level
            start += rng.uniform(*hold)
    return command


def step_log(tau, delay, *, noise=0.0, seed=0, dt=0.01, duration=60.0):
    """(t, command, measured velocity) of a step test at 1 / dt Hz."""
    t = np.arange(round(duration / dt) + 1) * dt
    command = staircase(t, seed)
    velocity = lag_response(t, command, t, tau, delay)
    velocity += np.random.default_rng(seed + 1).normal(0.0, noise, velocity.shape)
    return t, command, velocity


def write_log(path, t, command, velocity, **extra):
    columns = dict(zip(VELOCITY_LOG_COLUMNS, (t, *command.T, *velocity.T), strict=True))
    return write_table(path, columns | extra)


TAUS = (0.05, 0.25, 0.6)
DELAYS = (0.0, 0.04, 0.1)


def test_the_discretisation_is_exact_for_a_delay_between_samples():
    t = np.arange(501) * 0.01
    command = staircase(t, 3)[:, 0]
    for tau, delay in ((0.05, 0.043), (0.3, 0.0171), (0.6, 0.1)):
        exact = lag_response(t, command[:, None].repeat(3, axis=1), t, tau, delay)[:, 0]
        np.testing.assert_allclose(
            simulate_response(command, command[0], 0.01, tau, delay), exact, atol=1e-9
        )


@pytest.mark.parametrize("tau", TAUS)
@pytest.mark.parametrize("delay", DELAYS)
def test_the_fit_recovers_tau_and_delay_of_a_clean_log(tau, delay):
    result = identify_vehicle(*step_log(tau, delay, seed=7))
    for fit in result.axes:
        assert fit.usable, fit.message
        assert fit.response_time == pytest.approx(tau, rel=5e-4)
        assert fit.delay == pytest.approx(delay, abs=1e-4)
        assert fit.r_squared > 0.99999 and fit.rms < 1e-3
    assert result.command_delay == pytest.approx(delay, abs=1e-4)
    assert result.horizontal_response_time == pytest.approx(tau, rel=5e-4)
    assert result.vertical_response_time == pytest.approx(tau, rel=5e-4)
    assert not result.warnings and not result.resampled


@pytest.mark.parametrize("tau", TAUS)
@pytest.mark.parametrize("delay", DELAYS)
def test_the_fit_recovers_tau_and_delay_within_a_few_percent_with_velocity_noise(tau, delay):
    result = identify_vehicle(*step_log(tau, delay, noise=0.05, seed=11))
    for fit in result.axes:
        assert fit.usable, fit.message
        assert fit.response_time == pytest.approx(tau, rel=0.05)
        assert fit.delay == pytest.approx(delay, abs=0.005)  # half a sample
        assert fit.rms == pytest.approx(0.05, rel=0.1)  # the residual is the noise


def test_irregular_stamps_are_resampled_and_still_fitted():
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.007, 0.013, 6000))
    command = staircase(t, 2)
    velocity = lag_response(t, command, t, 0.3, 0.05)
    result = identify_vehicle(t, command, velocity)
    assert result.resampled and result.sample_time == pytest.approx(0.01, rel=0.02)
    for fit in result.axes:
        assert fit.response_time == pytest.approx(0.3, rel=0.01)
        assert fit.delay == pytest.approx(0.05, abs=0.002)


def test_an_axis_without_excitation_or_response_is_flagged_not_fitted():
    t, command, velocity = step_log(0.25, 0.04, noise=0.05, seed=3)
    command[:, 2] = 0.1  # z held: no step
    velocity[:, 1] = np.random.default_rng(0).normal(0.0, 0.05, len(t))  # y does not respond
    result = identify_vehicle(t, command, velocity)
    x, y, z = result.axes
    assert x.usable and x.response_time == pytest.approx(0.25, rel=0.05)
    assert z.status == "no-excitation" and "never changes by more than 0.2 m/s" in z.message
    assert z.response_time is None and z.delay is None and z.r_squared is None
    assert y.status == "poor-fit" and y.r_squared < 0.9 and y.response_time is None
    assert result.horizontal_response_time == x.response_time  # from x alone, with a warning
    assert result.vertical_response_time is None
    assert any("one axis only" in warning for warning in result.warnings)


def test_a_fit_at_the_search_bound_is_flagged():
    log = step_log(0.25, 0.1, seed=1)
    result = identify_vehicle(*log, IdentificationConfig(max_delay=0.06))
    assert all(fit.status == "at-bound" for fit in result.axes)
    assert "d at max_delay 0.06 s" in result.axes[0].message


def test_differing_horizontal_axes_are_averaged_with_a_warning():
    t, command, _ = step_log(0.25, 0.0)
    velocity = np.column_stack(
        [lag_response(t, command, t, tau, 0.03)[:, k] for k, tau in enumerate((0.4, 0.6, 0.2))]
    )
    result = identify_vehicle(t, command, velocity)
    assert result.horizontal_response_time == pytest.approx(0.5, rel=1e-3)
    assert result.vertical_response_time == pytest.approx(0.2, rel=1e-3)
    assert any("differ by more than 20%" in warning for warning in result.warnings)


def test_bad_arrays_are_input_errors():
    t, command, velocity = step_log(0.25, 0.0, duration=2.0)
    with pytest.raises(InputError, match="strictly increasing at row 5"):
        identify_vehicle(np.r_[t[:5], t[3], t[6:]], command, velocity)
    bad = velocity.copy()
    bad[7, 1] = np.nan
    with pytest.raises(InputError, match="velocity is not finite at row 7"):
        identify_vehicle(t, command, bad)
    with pytest.raises(InputError, match="shapes"):
        identify_vehicle(t, command[:, :2], velocity)
    with pytest.raises(InputError, match="at least 20"):
        identify_vehicle(t[:10], command[:10], velocity[:10])


def test_the_cli_prints_the_vehicle_lines_and_json(tmp_path, capsys):
    t, command, velocity = step_log(0.55, 0.04, noise=0.05, seed=4)
    log = write_log(tmp_path / "step.csv", t, command, velocity, battery=np.full(len(t), 16.0))
    assert main(["identify-vehicle", str(log)]) == 0
    out = capsys.readouterr().out
    assert "| axis | tau [s] | delay [s] | RMS [m/s] | R^2 | status |" in out
    pasted = tomllib.loads(out[out.index("[vehicle]") :])["vehicle"]
    assert set(pasted) == {
        "horizontal_response_time", "vertical_response_time", "command_delay",
        "vertical_command_delay",
    }  # fmt: skip
    assert pasted["horizontal_response_time"] == pytest.approx(0.55, rel=0.05)
    assert pasted["command_delay"] == pytest.approx(0.04, abs=0.005)
    assert pasted["vertical_command_delay"] == pytest.approx(0.04, abs=0.005)
    # the delay-free alternative is commented out: pasting the block gives the fit
    assert "# horizontal_response_time = " in out and "# command_delay = 0.0" in out
    T650_LIMITS.model_validate(T650_LIMITS.model_dump() | pasted)  # the lines are valid limits
    assert main(["identify-vehicle", str(log), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["axes"]["z"]["status"] == "ok"
    assert result["vertical_response_time"] == pytest.approx(0.55, rel=0.05)
    assert result["samples"] == len(t) and result["sample_time"] == pytest.approx(0.01)


def test_the_cli_reads_its_config_and_reports_what_it_cannot_identify(tmp_path, capsys):
    t, command, velocity = step_log(0.3, 0.02, seed=2)
    command[:, 2] = 0.0
    log = write_log(tmp_path / "flat.csv", t, command, velocity)
    assert main(["identify-vehicle", str(log)]) == 0
    out = capsys.readouterr().out
    assert "# vertical_response_time: not identified (z no-excitation" in out
    assert "z: no excitation" in out
    config = tmp_path / "id.toml"
    config.write_text("min_command_change = 5.0\n")
    assert main(["identify-vehicle", str(log), "--config", str(config)]) == 2
    assert "no axis identified" in capsys.readouterr().err
    config.write_text("max_delay = -1\n")
    assert main(["identify-vehicle", str(log), "--config", str(config)]) == 2
    assert "max_delay" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("command_vx", "nan", "line 7: column command_vx is not a finite number: 'nan'"),
        ("vz", "fast", "line 7: column vz is not a finite number: 'fast'"),
        ("t", "0.01", "line 7: timestamp 0.01 is before the previous row's 0.04"),
        ("t", "0.04", "line 7: timestamp 0.04 repeats the previous row's"),
        ("header", "cmd_vy", "missing column(s) command_vy"),
    ],
)
def test_bad_csv_logs_are_one_line_errors_naming_file_line_and_column(
    tmp_path, capsys, column, value, message
):
    t, command, velocity = step_log(0.25, 0.0, duration=1.0)
    lines = write_log(tmp_path / "log.csv", t, command, velocity).read_text().splitlines()
    if column == "header":
        lines[0] = lines[0].replace("command_vy", value)
    else:
        fields = lines[6].split(",")
        fields[VELOCITY_LOG_COLUMNS.index(column)] = value
        lines[6] = ",".join(fields)
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    assert main(["identify-vehicle", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and message in err and err.count("\n") == 1, err


def test_a_bag_needs_both_topics(tmp_path, capsys):
    for argv, message in (
        ([str(tmp_path / "flight.bag")], "a bag needs --command-topic and --velocity-topic"),
        ([str(tmp_path / "x.bag"), "--command-topic", "/c"], "needs both"),
    ):
        assert main(["identify-vehicle", *argv]) == 2
        assert message in capsys.readouterr().err


def _write_flight_bag(path, tau, delay, *, odometry=True, stamped_command=True):
    """A hand-flown step test as a bag: TwistStamped (or Twist) commands at ~20 Hz on
    /uav/cmd_vel, stamped independently of the vehicle's odometry at 50 Hz on /uav/odom while it
    yaws, so that the twist's body frame differs from the world."""
    jitter = np.random.default_rng(8).uniform(0.0, 0.04, 1200)
    t_command = np.sort(np.arange(1200) * 0.05 + jitter)
    command = staircase(t_command, 9)
    t_odom = 0.013 + np.arange(2990) * 0.02
    velocity = lag_response(t_command, command, t_odom, tau, delay)
    messages = []
    with BagWriter(path) as writer:
        for tc, c in zip(t_command, command, strict=True):
            if stamped_command:
                messages.append((tc, lambda tc=tc, c=c: writer.twist("/uav/cmd_vel", tc, c, 0.0)))
            else:
                linear = writer._vector(c)
                twist = writer._types["geometry_msgs/msg/Twist"](
                    linear=linear, angular=writer._vector((0.0, 0.0, 0.0))
                )
                messages.append((tc, lambda tc=tc, m=twist: writer._write(
                    "/uav/cmd_vel", "geometry_msgs/msg/Twist", tc, m)))  # fmt: skip
        for to, v in zip(t_odom, velocity, strict=True):
            attitude = (0.05 * math.sin(to), -0.04 * math.cos(to), 0.3 * to)
            if odometry:
                messages.append((to, lambda to=to, v=v, a=attitude: writer.odometry(
                    "/uav/odom", to, (0.0, 0.0, 5.0), a, v, 0.3, "uav")))  # fmt: skip
            else:
                messages.append((to, lambda to=to, v=v: writer.twist("/uav/odom", to, v, 0.0)))
        for _, write in sorted(messages, key=lambda item: item[0]):
            write()
    return t_odom, velocity


@pytest.mark.parametrize(
    ("suffix", "odometry", "stamped"), [(".bag", True, True), (".mcap", False, False)]
)
def test_a_bag_is_read_in_the_world_frame_and_fitted(tmp_path, capsys, suffix, odometry, stamped):
    path = tmp_path / f"flight{suffix}"
    t_odom, velocity = _write_flight_bag(
        path, 0.45, 0.06, odometry=odometry, stamped_command=stamped
    )
    log = read_bag_velocity_log(path, "/uav/cmd_vel", "/uav/odom")
    np.testing.assert_allclose(log.t, t_odom, atol=1e-9)
    np.testing.assert_allclose(log.velocity, velocity, atol=1e-9)  # body twist -> world
    argv = ["identify-vehicle", str(path), "--command-topic", "/uav/cmd_vel"]
    assert main([*argv, "--velocity-topic", "/uav/odom", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    for axis in "xyz":  # each command change lands within 10 ms (half a velocity step)
        fit = result["axes"][axis]
        assert fit["response_time"] == pytest.approx(0.45, rel=0.005)
        assert fit["delay"] == pytest.approx(0.06, abs=0.004)


def test_bag_topics_of_the_wrong_type_or_missing_are_named(tmp_path, capsys):
    path = tmp_path / "flight.bag"
    _write_flight_bag(path, 0.3, 0.0)
    cases = [
        ("/uav/odom", "/uav/odom", "both /uav/odom"),
        ("/uav/odom", "/uav/cmd_vel", "topic /uav/odom has type nav_msgs/msg/Odometry"),
        ("/uav/cmd_vel", "/nope", "no topic '/nope'; topics: /uav/cmd_vel, /uav/odom"),
    ]
    for command_topic, velocity_topic, message in cases:
        argv = ["identify-vehicle", str(path), "--command-topic", command_topic]
        assert main([*argv, "--velocity-topic", velocity_topic]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err


# --- the simulator's vehicle interfaces (curvitrack.sim.step_test flies them) -----------------


def _identify_simulated(config, **options):
    from curvitrack.sim.step_test import fly_step_test

    log = fly_step_test(config, rate=50.0, **options)
    return identify_vehicle(log.t, log.command, log.velocity)


@pytest.mark.parametrize(
    ("horizontal", "vertical", "delay"), [(0.56, 0.25, 0.0), (0.56, 0.25, 0.04), (0.3, 0.1, 0.1)]
)
def test_the_simulators_velocity_lag_vehicle_is_recovered(horizontal, vertical, delay):
    from curvitrack.sim.chase_config import ChaseConfig
    from curvitrack.sim.vehicle_config import VelocityLagConfig

    lag = VelocityLagConfig(
        horizontal_time_constant=horizontal, vertical_time_constant=vertical, delay=delay
    )
    result = _identify_simulated(ChaseConfig(vehicle_interface="velocity-lag", velocity_lag=lag))
    assert all(fit.usable and fit.r_squared > 0.9999 for fit in result.axes)
    for fit in result.axes:
        assert fit.delay == pytest.approx(delay, abs=1e-4)
    assert result.horizontal_response_time == pytest.approx(horizontal, rel=5e-4)
    assert result.vertical_response_time == pytest.approx(vertical, rel=5e-4)
    assert result.command_delay == pytest.approx(delay, abs=1e-4)


def test_the_simulators_noisy_step_test_csv_gives_its_vehicle_lines(tmp_path, capsys):
    from curvitrack.sim.chase_config import ChaseConfig
    from curvitrack.sim.odometry import OdometryConfig
    from curvitrack.sim.step_test import fly_step_test, write_step_test_csv
    from curvitrack.sim.vehicle_config import VelocityLagConfig

    config = ChaseConfig(
        vehicle_interface="velocity-lag",
        velocity_lag=VelocityLagConfig(delay=0.04),
        odometry=OdometryConfig(velocity_std=0.05),
    )
    path = write_step_test_csv(fly_step_test(config, rate=50.0, seed=3), tmp_path / "step.csv")
    assert main(["identify-vehicle", str(path)]) == 0
    out = capsys.readouterr().out
    pasted = tomllib.loads(out[out.index("[vehicle]") :])["vehicle"]
    lag = config.velocity_lag
    assert pasted["horizontal_response_time"] == pytest.approx(
        lag.horizontal_time_constant, rel=0.05
    )
    assert pasted["vertical_response_time"] == pytest.approx(lag.vertical_time_constant, rel=0.05)
    assert pasted["command_delay"] == pytest.approx(lag.delay, abs=0.005)


def test_the_px4_velocity_interface_responds_as_its_velocity_gains_with_a_tilt_delay():
    from curvitrack.sim.chase_config import ChaseConfig

    config = ChaseConfig(vehicle_interface="px4-velocity")
    gains = config.px4_velocity
    result = _identify_simulated(config)
    x, y, z = result.axes
    assert x.usable and y.usable and z.usable
    assert x.r_squared > 0.99 and y.r_squared > 0.99
    assert z.r_squared > 0.95  # the -2 m/s step is cut at MPC_Z_VEL_MAX_DN: not a lag there
    assert x.response_time == pytest.approx(y.response_time, rel=1e-3)
    # the time to 63 % of a step, tau + d, is the velocity P gain's 1 / K_P ...
    assert x.response_time + x.delay == pytest.approx(1.0 / gains.xy_vel_p_acc, rel=0.25)
    assert z.response_time + z.delay == pytest.approx(1.0 / gains.z_vel_p_acc, rel=0.25)
    # ... but the horizontal response starts only once the vehicle has tilted: a delay
    assert x.delay > 0.1 and x.delay > 3 * z.delay
    assert result.command_delay == max(x.delay, y.delay)
    assert result.vertical_command_delay == z.delay  # each axis group its own delay
    # the delay-free alternative absorbs the tilt's delay into a longer lag
    assert x.response_time < x.equivalent_lag < x.response_time + 2.0 * x.delay
    assert result.equivalent_horizontal_response_time == pytest.approx(x.equivalent_lag, rel=1e-3)
    assert result.equivalent_vertical_response_time == z.equivalent_lag
    assert not any("delays" in warning for warning in result.warnings)


def test_bag_velocity_before_the_first_command_or_not_finite_is_dropped_and_counted(tmp_path):
    path = tmp_path / "dirty.mcap"
    with BagWriter(path) as writer:
        for k in range(30):
            t = 0.02 * k
            if k >= 5:
                writer.twist("/cmd", t, (1.0, 0.0, 0.0) if k >= 10 else (0.0, 0.0, 0.0), 0.0)
            velocity = (math.nan, 0.0, 0.0) if k == 20 else (0.0, 0.0, 0.0)
            writer.twist("/vel", t + 0.001, velocity, 0.0)
    log = read_bag_velocity_log(path, "/cmd", "/vel")
    assert log.skipped.counts == {
        "non-finite value or zero quaternion on /vel": 1,
        "velocity before the first command": 5,  # 0.001 .. 0.081 s; 0.101 s is nearest 0.1 s
    }
    assert log.t[0] == pytest.approx(0.101) and len(log) == 24
    np.testing.assert_array_equal(log.command[:5, 0], 0.0)  # 0.101 .. 0.181 s
    np.testing.assert_array_equal(log.command[5:, 0], 1.0)  # from 0.201 s, nearest to 0.2 s
