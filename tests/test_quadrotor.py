"""Quadrotor plant, MRS-like inner loop and rangefinder: hover, step, circle, heading, timeout,
limits, contact and rangefinder geometry/noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from curvitrack.control.constraints import constraint_set
from curvitrack.errors import InputError
from curvitrack.geometry import angle_difference, rotation_zyx
from curvitrack.sim.inner_loop import InnerLoop, ReferenceTracker
from curvitrack.sim.quadrotor import Quadrotor
from curvitrack.sim.quadrotor_config import (
    ControllerConfig,
    QuadrotorConfig,
    RangefinderConfig,
    TrackerConfig,
    UAVSimConfig,
)
from curvitrack.sim.rangefinder import DeckPlate, Rangefinder
from curvitrack.sim.uav_simulator import UAVSimulator
from curvitrack.sim.vehicle import VehicleStart

MPC_DT = 0.05  # [s] reference period of these tests: the MPC's 20 Hz minimum (paper)


def fly(sim: UAVSimulator, duration: float, reference, record=None):
    """Send ``reference(t) -> (velocity, heading_rate)`` at 20 Hz for ``duration`` [s]; collect
    ``record(sim)`` after each period."""
    rows = []
    n = round(duration / MPC_DT)
    t0 = sim.time
    for k in range(n):
        t = t0 + k * MPC_DT
        if reference is not None:
            velocity, heading_rate = reference(t)
            sim.command(t, velocity, heading_rate)
        sim.advance(t0 + (k + 1) * MPC_DT)
        if record is not None:
            rows.append(record(sim))
    return np.array(rows)


# -- plant ------------------------------------------------------------------------------------


def test_free_fall_and_motor_lag():
    config = QuadrotorConfig(drag_xy=0.0, drag_z=0.0, min_motor_thrust=0.0)
    quad = Quadrotor(config, position=(0, 0, 10))
    hover = config.mass * config.gravity / 4
    assert quad.state.thrust == pytest.approx(config.mass * config.gravity)
    quad.step(1e-3, (0, 0, 0, 0))
    # after one motor time constant the thrust has decayed to exp(-1) of hover
    steps = round(config.motor_time_constant / 1e-3) - 1
    for _ in range(steps):
        quad.step(1e-3, (0, 0, 0, 0))
    assert quad.state.motor_thrusts == pytest.approx([hover * math.exp(-1)] * 4, rel=1e-6)
    for _ in range(2000):
        quad.step(1e-3, (0, 0, 0, 0))
    state = quad.state
    assert state.acceleration[2] == pytest.approx(-config.gravity, abs=1e-6)
    assert np.allclose(state.rotation, np.eye(3))


def test_torque_signs_and_orthonormal_attitude():
    config = QuadrotorConfig()
    hover = config.mass * config.gravity / 4
    quad = Quadrotor(config, position=(0, 0, 10))
    for _ in range(20):  # rotors 1, 3 spin up: +yaw torque
        quad.step(0.005, (hover + 1, hover - 1, hover + 1, hover - 1))
    assert quad.state.body_rates[2] > 0 and quad.state.heading_rate > 0
    quad = Quadrotor(config, position=(0, 0, 10))
    for _ in range(20):  # left rotors (1, 2) up: +roll, body y tilts up, thrust leans to -y
        quad.step(0.005, (hover + 1, hover + 1, hover - 1, hover - 1))
    assert quad.state.body_rates[0] > 0
    rng = np.random.default_rng(1)
    for _ in range(4000):
        quad.step(0.005, hover + rng.uniform(-2, 2, 4))
    rotation = quad.state.rotation
    assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)


def test_plant_rejects_bad_input():
    quad = Quadrotor()
    with pytest.raises(InputError, match="dt"):
        quad.step(0.0, (1, 1, 1, 1))
    with pytest.raises(InputError, match=r"motor_commands\[2\]"):
        quad.step(0.01, (1, 1, math.nan, 1))
    with pytest.raises(InputError, match="4 entries"):
        quad.step(0.01, (1, 1, 1))
    with pytest.raises(InputError, match=r"position\[1\]"):
        Quadrotor(position=(0, math.inf, 0))
    with pytest.raises(ValueError, match="cannot lift"):
        QuadrotorConfig(max_motor_thrust=5.0)
    with pytest.raises(ValueError, match="plant_dt"):
        UAVSimConfig(plant_dt=0.01, controller=ControllerConfig(rate=200.0))
    with pytest.raises(ValueError, match="acceleration_gain"):
        UAVSimConfig(tracker=TrackerConfig(acceleration_gain=150.0))


def test_rest_on_surface_moves_with_it():
    quad = Quadrotor(position=(0, 0, 0.05))
    for _ in range(100):  # rotors off, the deck heaves up at 0.2 m/s
        quad.step(0.005, (0, 0, 0, 0))
        quad.rest_on(0.2 * quad.time, (1.0, 0.0, 0.2))
    state = quad.state
    assert state.position[2] == pytest.approx(0.2 * quad.time)
    assert np.allclose(state.velocity, (1.0, 0.0, 0.2))
    assert not Quadrotor(position=(0, 0, 1)).rest_on(0.0)


# -- closed inner loop ------------------------------------------------------------------------


def test_hover_holds_position_at_hover_thrust():
    config = UAVSimConfig()
    sim = UAVSimulator(config, start=VehicleStart.at(position=(1.0, -2.0, 5.0), heading=0.7))
    positions = fly(sim, 5.0, None, lambda s: s.state.position)
    assert sim.inner_loop.hovering(sim.time)
    assert np.abs(positions - (1.0, -2.0, 5.0)).max() < 0.02
    q = config.quadrotor
    assert sim.state.thrust == pytest.approx(q.mass * q.gravity, rel=0.005)
    assert sim.state.heading == pytest.approx(0.7, abs=1e-3)


def test_hover_with_mass_error_converges_by_integral_action():
    heavy = QuadrotorConfig(mass=3.9)  # plant 8% heavier than the controller's 3.6 kg model
    config = UAVSimConfig()
    sim = UAVSimulator(config, start=VehicleStart.at(position=(0, 0, 5)))
    sim.quadrotor = Quadrotor(heavy, position=(0, 0, 5))
    z = fly(sim, 20.0, None, lambda s: s.state.position[2])
    assert z.min() > 4.8  # the sag stays bounded
    assert abs(z[-20:] - 5.0).max() < 0.02  # and the integral removes it
    assert sim.state.thrust == pytest.approx(3.9 * heavy.gravity, rel=0.01)


def test_velocity_step_respects_the_constraint_set():
    limits = constraint_set("medium")  # horizontal 4 m/s, 2 m/s^2, 40 m/s^3
    sim = UAVSimulator(UAVSimConfig(), limits, start=VehicleStart.at(position=(0, 0, 5)))
    plant_dt = sim.config.plant_dt

    def record(s):
        ref = s.reference
        return [
            s.time,
            s.state.velocity[0],
            math.hypot(*s.state.acceleration[:2]),
            s.state.position[2],
            ref.velocity[0],
            math.hypot(*ref.acceleration[:2]),
            math.hypot(*ref.jerk[:2]),
            abs(s.state.velocity[1]),
        ]

    rows = fly(sim, 6.0, lambda t: ((1.0, 0.0, 0.0), 0.0), record)
    t, vx, acc, z, ref_v, ref_acc, ref_jerk, vy = rows.T
    # the reference stays within the set and never overshoots the 1 m/s target
    assert ref_acc.max() <= limits.horizontal.acceleration + 1e-9
    assert ref_jerk.max() <= limits.horizontal.jerk + 1e-9
    assert ref_v.max() <= 1.0 + 1e-9
    # it cannot reach 1 m/s faster than the acceleration limit allows
    assert t[np.argmax(ref_v > 0.999)] >= 1.0 / limits.horizontal.acceleration
    # the UAV settles within 5 % in 2 s, overshoots by less than 5 %, keeps its altitude
    assert np.all(np.abs(vx[t > 2.0] - 1.0) < 0.05)
    assert vx.max() < 1.05
    assert np.abs(z - 5.0).max() < 0.03
    assert vy.max() < 1e-6
    # its own acceleration exceeds the reference's limit only by the feedback on the tracking lag
    assert acc.max() < 1.6 * limits.horizontal.acceleration
    # the plant step is converged: half the step gives the same response within 1 cm/s
    fine = UAVSimulator(
        UAVSimConfig(plant_dt=plant_dt / 2), limits, start=VehicleStart.at(position=(0, 0, 5))
    )
    vx_fine = fly(fine, 6.0, lambda t: ((1.0, 0.0, 0.0), 0.0), lambda s: s.state.velocity[0])
    assert np.abs(vx_fine - vx).max() < 0.01


def test_circle_is_tracked_with_bounded_error():
    radius, speed = 5.0, 2.0
    omega = speed / radius
    sim = UAVSimulator(start=VehicleStart.at(position=(radius, 0.0, 5.0), heading=math.pi / 2))

    def reference(t):
        return (-speed * math.sin(omega * t), speed * math.cos(omega * t), 0.0), omega

    def record(s):
        p = s.state.position
        return [
            math.hypot(p[0], p[1]) - radius,
            np.linalg.norm(s.reference.position - p),
            p[2],
            float(angle_difference(s.state.heading, s.reference.heading)),
            *s.mpc_state()[[2, 5]].tolist(),
        ]

    rows = fly(sim, 2 * math.pi / omega, reference, record)
    radial, to_reference, z, heading_error, ax, ay = rows.T
    steady = slice(40, None)  # after 2 s
    assert np.abs(radial[steady]).max() < 0.35
    assert to_reference[steady].max() < 0.25
    assert np.abs(z - 5.0).max() < 0.05
    assert np.abs(heading_error[steady]).max() < 0.05
    # the MPC's state sees the centripetal acceleration v^2 / r
    centripetal = np.hypot(ax, ay)[steady]
    assert np.median(centripetal) == pytest.approx(speed**2 / radius, rel=0.1)


def test_heading_rate_reference_turns_the_yaw_across_pi():
    limits = constraint_set("fast")
    sim = UAVSimulator(
        UAVSimConfig(), limits, start=VehicleStart.at(position=(0, 0, 5), heading=2.5)
    )
    rows = fly(
        sim,
        3.0,
        lambda t: ((0.0, 0.0, 0.0), 1.0),
        lambda s: [s.state.heading, s.state.heading_rate, s.reference.heading_rate],
    )
    heading, rate, ref_rate = rows.T
    assert ref_rate.max() <= 1.0 + 1e-9
    assert rate[-1] == pytest.approx(1.0, abs=0.05)
    assert np.all((heading >= -math.pi) & (heading < math.pi))
    # turned about 3 rad minus the ramp-up (1 rad/s at 2 rad/s^2: ~0.25 rad lost); wrapped past pi
    turned = float(np.sum(angle_difference(heading[1:], heading[:-1]))) + float(
        angle_difference(heading[0], 2.5)
    )
    assert 2.6 < turned < 3.0
    assert heading[-1] < 0
    position = sim.state.position
    assert np.linalg.norm(position - (0, 0, 5)) < 0.02


def test_hover_after_reference_timeout():
    limits = constraint_set("medium")
    sim = UAVSimulator(UAVSimConfig(), limits, start=VehicleStart.at(position=(0, 0, 5)))
    fly(sim, 3.0, lambda t: ((2.0, 0.0, 0.0), 0.0))
    last = sim.time - MPC_DT
    assert not sim.inner_loop.hovering(last + 0.5)
    assert sim.inner_loop.hovering(last + 0.5 + 1e-6)
    # until the timeout the held reference keeps the UAV going
    sim.advance(last + 0.5)
    assert sim.reference.velocity[0] == pytest.approx(2.0)
    rows = fly(
        sim,
        6.0,
        None,
        lambda s: [
            *s.state.position,
            s.state.velocity[0],
            math.hypot(*s.reference.acceleration[:2]),
        ],
    )
    assert rows[:, 4].max() <= limits.horizontal.acceleration + 1e-9  # stops within the set
    assert abs(rows[-1, 3]) < 0.01
    stop = sim.reference.position
    assert (rows[:, 0] - stop[0]).max() < 0.1  # overshoot while the integral unwinds
    assert np.abs(rows[-20:, :3] - rows[-1, :3]).max() < 0.01  # holds position
    assert np.abs(rows[:, 2] - 5.0).max() < 0.05


def test_thrust_and_tilt_limits_hold():
    max_tilt = math.radians(20.0)
    config = UAVSimConfig(
        quadrotor=QuadrotorConfig(max_motor_thrust=12.0),  # thrust-to-weight 1.36
        controller=ControllerConfig(max_tilt=max_tilt),
    )
    sim = UAVSimulator(config, constraint_set("fast"), start=VehicleStart.at(position=(0, 0, 5)))
    quad = config.quadrotor
    plant, loop, dt = sim.quadrotor, sim.inner_loop, config.plant_dt
    motors, tilts, rows = [], [], []
    for k in range(round(6.0 / MPC_DT)):  # fly() plant step by plant step, seeing every command
        t = k * MPC_DT
        sim.command(t, (8.0, 0.0, 4.0 if t < 2 else 0.0), 1.0)
        for _ in range(round(MPC_DT / dt)):
            commands = loop.update_plant(plant.time, plant.array)
            motors.append(commands)
            plant.step(dt, commands)
            tilts.append(plant.state.tilt)
        rows.append(plant.state.position[2])
    rows = np.array(rows)
    motors = np.array(motors)
    assert motors.min() >= quad.min_motor_thrust - 1e-9
    assert motors.max() <= quad.max_motor_thrust + 1e-9
    assert np.max(motors.sum(axis=1)) <= quad.max_total_thrust + 1e-9
    # the commanded tilt is capped; the attitude overshoots it briefly by the rate loop's lag
    assert max(tilts) < max_tilt + math.radians(3.0)
    assert np.isfinite(rows).all()
    # altitude has priority: the climb does not fall behind and the UAV never sinks
    assert rows.min() > 4.95


def test_reference_tracker_limits_norm_of_diagonal_command():
    limits = constraint_set("fast")
    tracker = ReferenceTracker(TrackerConfig(), limits)
    tracker.reset((0, 0, 0), (0, 0, 0), 0.0)
    for _ in range(600):
        tracker.step(0.01, (8.0, 8.0, 9.0), 5.0)
    ref = tracker.reference
    assert math.hypot(*ref.velocity[:2]) == pytest.approx(limits.horizontal.speed)
    assert ref.velocity[2] == pytest.approx(limits.vertical.speed)
    assert ref.heading_rate == pytest.approx(limits.heading.speed)


def test_inner_loop_rejects_bad_references():
    loop = InnerLoop()
    with pytest.raises(InputError, match=r"velocity\[1\]"):
        loop.set_reference(0.0, (1.0, math.nan, 0.0), 0.0)
    with pytest.raises(InputError, match="velocity must have shape"):
        loop.set_reference(0.0, (1.0, 0.0), 0.0)
    with pytest.raises(InputError, match="heading_rate"):
        loop.set_reference(0.0, (1.0, 0.0, 0.0), math.inf)
    loop.set_reference(1.0, (1.0, 0.0, 0.0), 0.0)
    with pytest.raises(InputError, match="before the previous"):
        loop.set_reference(0.5, (1.0, 0.0, 0.0), 0.0)
    sim = UAVSimulator()
    sim.advance(1.0)
    with pytest.raises(InputError, match="until_t"):
        sim.advance(0.5)
    with pytest.raises(InputError, match="until_t"):
        sim.advance(math.nan)


def test_update_from_state_snapshot_matches_fast_path():
    sim_a = UAVSimulator(start=VehicleStart.at(position=(0, 0, 5)))
    sim_b = UAVSimulator(start=VehicleStart.at(position=(0, 0, 5)))
    for sim in (sim_a, sim_b):
        sim.command(0.0, (1.0, 0.5, 0.2), 0.3)
    dt = sim_b.config.plant_dt
    sim_a.advance(1.0)
    for _ in range(round(1.0 / dt)):
        quad = sim_b.quadrotor
        quad.step(dt, sim_b.inner_loop.update(quad.time, quad.state))
    assert np.allclose(sim_a.mpc_state(), sim_b.mpc_state(), atol=1e-9)
    state = sim_a.mpc_state()
    s = sim_a.state
    assert state.shape == (12,)
    assert np.allclose(state[[0, 3, 6]], s.position)
    assert np.allclose(state[[1, 4, 7]], s.velocity)
    assert state[9] == pytest.approx(s.heading) and state[10] == pytest.approx(s.heading_rate)
    # mpc_state reads the plant's floats; the snapshot's arrays hold the same numbers.
    from_snapshot = np.column_stack(
        (
            [*s.position, s.heading],
            [*s.velocity, s.heading_rate],
            [*s.acceleration, s.heading_acceleration],
        )
    ).ravel()
    np.testing.assert_array_equal(state, from_snapshot)


# -- rangefinder ------------------------------------------------------------------------------

LEVEL = np.eye(3)
DECK = (2.0, 2.0)


def test_rangefinder_sees_deck_then_water():
    finder = Rangefinder(RangefinderConfig(noise_sigma=0.0))
    deck = (10.0, 0.0, 1.0)
    over_deck = finder.true_range((10.5, 0.5, 5.0), LEVEL, 0.2, DeckPlate(deck, DECK))
    assert over_deck.surface == "deck" and over_deck.range == pytest.approx(4.0)
    beyond = finder.true_range((11.5, 0.0, 5.0), LEVEL, 0.2, DeckPlate(deck, DECK))
    assert beyond.surface == "water" and beyond.range == pytest.approx(4.8)
    no_deck = finder.true_range((0.0, 0.0, 5.0), LEVEL, -0.3)
    assert no_deck.range == pytest.approx(5.3)
    # rolled UAV: the beam is slanted, the range is longer by 1 / cos(roll)
    roll = math.radians(10.0)
    slanted = finder.true_range(
        (10.0, 0.0, 5.0), rotation_zyx(roll, 0.0, 0.0), 0.0, DeckPlate(deck, DECK)
    )
    assert slanted.surface == "deck" and slanted.range == pytest.approx(4.0 / math.cos(roll))
    # pitched deck (heave pitch 10 deg): the hit point is on the tilted plane
    pitch = math.radians(10.0)
    tilted = finder.true_range(
        (10.5, 0.0, 5.0), LEVEL, 0.0, DeckPlate(deck, DECK, rotation_zyx(0.0, pitch, 0.0))
    )
    assert tilted.range == pytest.approx(4.0 + 0.5 * math.tan(pitch), rel=1e-9)


def test_rangefinder_no_return_cases():
    finder = Rangefinder(RangefinderConfig(noise_sigma=0.0, mount_offset=(0.0, 0.0, -0.1)))
    assert finder.true_range((0, 0, 41.0), LEVEL, 0.0) is None  # beyond 40 m
    upside_down = rotation_zyx(math.pi, 0.0, 0.0)
    assert finder.true_range((0, 0, 5.0), upside_down, 0.0) is None
    assert finder.true_range((0, 0, -1.0), LEVEL, 0.0) is None  # under water
    mounted = finder.true_range((0, 0, 5.0), LEVEL, 0.0)
    assert mounted.range == pytest.approx(4.9)  # 10 cm below the body origin
    with pytest.raises(InputError, match="deck_size must be positive"):
        DeckPlate((0, 0, 1), (2.0, 0.0))
    with pytest.raises(InputError, match=r"deck_center\[1\]"):
        DeckPlate((0, math.nan, 1), DECK)
    with pytest.raises(InputError, match=r"position\[2\]"):
        finder.true_range((0, 0, math.nan), LEVEL, 0.0)
    with pytest.raises(InputError, match="rotation must have shape"):
        finder.true_range((0, 0, 5), np.eye(2), 0.0)


def test_rangefinder_noise_statistics():
    config = RangefinderConfig()
    finder = Rangefinder(config, np.random.default_rng(7))
    n = 4000
    readings = np.array(
        [
            finder.measure((0.3, 0.0, 6.0), LEVEL, 0.0, DeckPlate((0, 0, 1.0), DECK)).range
            for _ in range(n)
        ]
    )
    errors = readings - 5.0
    assert abs(errors.mean()) < 4 * config.noise_sigma / math.sqrt(n)
    assert errors.std() == pytest.approx(config.noise_sigma, rel=0.05)
