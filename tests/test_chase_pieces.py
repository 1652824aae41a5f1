"""The pieces of the chase loop on their own: ChaseWorld, SensorSuite, ChaseLog, ChaseConfig."""

from __future__ import annotations

import math

import numpy as np
import pytest

from curvitrack.control.autopilot import Autopilot
from curvitrack.errors import InputError
from curvitrack.prediction.measurements import (
    ImuMeasurement,
    PoseMeasurement,
    PositionMeasurement,
    RangefinderMeasurement,
    arrival_time,
)
from curvitrack.sim.chase_config import ChaseConfig
from curvitrack.sim.chase_log import ChaseLog, RunSummary
from curvitrack.sim.chase_world import ChaseWorld
from curvitrack.sim.sensor_suite import Schedule, SensorSuite
from curvitrack.sim.uav_simulator import UAVSimulator
from curvitrack.sim.vehicle import VehicleStart

FOLLOWING = ChaseConfig(scenario="straight", uav_start="following", sea_state="moderate")


def place_uav(world: ChaseWorld, offset_body_y: float, gear_above_deck: float, vz: float):
    """Put the UAV ``offset_body_y`` [m] to the vessel's left, its gear at the given height above
    the deck, moving with the vessel and at ``vz`` [m/s]."""
    s, m = world.vessel.state, world.config.mission
    heading = world.vessel.heading
    x = s.x - offset_body_y * math.sin(heading)
    y = s.y + offset_body_y * math.cos(heading)
    z = world.deck.z + m.gear_height + gear_above_deck
    velocity = (*world.vessel.velocity_world, vz)
    start = VehicleStart.at((x, y, z), heading, velocity)
    world.uav = UAVSimulator(world.config.uav, world.config.mpc.constraints, start)


def test_the_world_starts_following_and_advances_on_its_clock():
    world = ChaseWorld(FOLLOWING, seed=1)
    quad = world.uav_state
    np.testing.assert_allclose(quad.velocity[:2], world.vessel.velocity_world)
    m = FOLLOWING.mission
    assert quad.position[2] == pytest.approx(world.deck.z + m.gear_height + m.follow_height)
    dt = FOLLOWING.vessel_sim.dt
    assert world.advance(2 * dt) is None  # two clock steps at once
    assert world.t == 2 * dt and world.vessel.t == pytest.approx(2 * dt)
    assert world.uav.time == pytest.approx(2 * dt)
    with pytest.raises(InputError, match="not a later clock time"):
        world.advance(2.5 * dt)
    with pytest.raises(InputError, match="not a later clock time"):
        world.advance(dt)


def test_gear_on_the_deck_is_a_touchdown_with_the_vertical_speed_relative_to_the_deck():
    world = ChaseWorld(FOLLOWING, seed=2)
    place_uav(world, offset_body_y=0.3, gear_above_deck=-0.01, vz=-0.6)
    contact = world.contact()
    assert contact.kind == "touchdown" and contact.success
    assert contact.offset == pytest.approx(0.3, abs=1e-9)
    assert contact.vertical_speed == pytest.approx(-0.6 - world.deck.vz)
    place_uav(world, offset_body_y=0.3, gear_above_deck=0.05, vz=-0.6)
    assert world.contact() is None  # above the deck


def test_gear_in_the_water_beside_the_deck_is_a_crash():
    world = ChaseWorld(FOLLOWING, seed=2)
    s = world.vessel.state
    place_uav(world, offset_body_y=5.0, gear_above_deck=0.0, vz=-1.0)
    water = world.water_elevation(*world.uav_state.position[:2])
    m = FOLLOWING.mission
    x, y, _ = world.uav_state.position
    start = VehicleStart.at((x, y, water + m.gear_height - 0.01), s.heading)
    world.uav = UAVSimulator(FOLLOWING.uav, FOLLOWING.mpc.constraints, start)
    contact = world.contact()
    assert contact.kind == "crash" and not contact.success
    assert contact.offset == pytest.approx(5.0, abs=1e-9)


def poll_for(suite: SensorSuite, world: ChaseWorld, duration: float):
    """Poll every clock step for ``duration`` [s] (the UAV hovers its start); (t, arrived)."""
    dt = world.config.vessel_sim.dt
    out = []
    for k in range(round(duration / dt)):
        if k:
            world.advance(k * dt)
        out.append((world.t, suite.poll(world)))
    return out


def test_the_suite_delivers_camera_poses_after_their_latency_and_the_rangefinder_each_tick():
    config = FOLLOWING
    world, suite = ChaseWorld(config, seed=3), SensorSuite(config, seed=3)
    polls = poll_for(suite, world, 1.0)
    assert suite.frames == 30 and suite.detections >= 25  # 30 Hz, the deck below
    arrived = [(t, m) for t, batch in polls for m in batch]
    poses = [m for _, m in arrived if isinstance(m, PoseMeasurement)]
    ranges = [m for _, m in arrived if isinstance(m, RangefinderMeasurement)]
    assert len(poses) == suite.detections - sum(  # the last ones are still in flight
        1 for p in suite._in_flight if isinstance(p[2], PoseMeasurement)
    )
    for t, m in arrived:
        assert arrival_time(m) <= t + 1e-9 and arrival_time(m) > t - config.vessel_sim.dt
    assert all(
        p.t_received == pytest.approx(p.t + config.sensor_suite.apriltag.latency) for p in poses
    )
    assert len(ranges) == 20  # one per 20 Hz control tick
    heights = np.array([r.height for r in ranges])
    np.testing.assert_allclose(heights, config.mission.follow_height, atol=0.15)


def test_the_suite_adds_the_baselines_sensors_and_is_reproducible():
    config = FOLLOWING.model_copy(update={"sensors": ("apriltag", "uvdar", "gnss", "imu")})
    kinds = set()
    runs = []
    for _ in range(2):
        world, suite = ChaseWorld(config, seed=4), SensorSuite(config, seed=4)
        batch = [m for _, ms in poll_for(suite, world, 1.0) for m in ms]
        runs.append(batch)
        kinds |= {(type(m), m.sensor) for m in batch}
    assert kinds == {
        (PoseMeasurement, "apriltag"),
        (PoseMeasurement, "uvdar"),
        (PositionMeasurement, "gnss"),
        (ImuMeasurement, "imu"),
        (RangefinderMeasurement, "rangefinder"),
    }
    assert runs[0] == runs[1]


def test_a_schedule_takes_the_first_clock_time_at_or_after_each_sample_time():
    schedule = Schedule(30.0)
    due = [k * 0.025 for k in range(40) if schedule.due(k * 0.025)]
    assert len(due) == 30  # [0, 1) s of a 40 Hz clock at 30 Hz
    np.testing.assert_array_less(np.diff(due), 0.05 + 1e-9)


def test_the_log_records_one_row_per_tick_and_its_summary():
    config = FOLLOWING
    world, autopilot, log = ChaseWorld(config, seed=5), None, ChaseLog()
    autopilot = Autopilot(config.autopilot_config("curvitrack"))
    for k in range(3):
        if k:
            world.advance(k * 0.05)
        command = autopilot.tick(world.t, world.uav.mpc_state())
        log.record(world, command)
    summary = RunSummary(
        predictor="curvitrack", seed=5, contact=None, simulated=world.t, wall_time=0.5,
        frames=4, detections=3, events=[], attempts=[], failures=["x"],
    )  # fmt: skip
    result = log.result(summary)
    np.testing.assert_allclose(result.t, [0.0, 0.05, 0.1])
    assert result.uav.shape == result.deck.shape == (3, 3)
    np.testing.assert_allclose(result.distance, np.hypot(*(result.uav - result.deck)[:, :2].T))
    assert result.mode == ["search"] * 3 and np.all(np.isinf(result.marker_age))
    assert result.real_time_factor == pytest.approx(0.1 / 0.5)
    assert (result.frames, result.measurements, result.failures) == (4, 3, ["x"])


def test_the_chase_config_builds_the_autopilots_config():
    config = FOLLOWING.model_copy(update={"heave_predictor": False})
    autopilot = config.autopilot_config("lkf12")
    assert autopilot.predictor == "lkf12" and not autopilot.heave_predictor
    assert autopilot.mpc == config.mpc and autopilot.mission == config.mission
    assert autopilot.vehicle.camera_range == config.sensor_suite.apriltag.camera.max_range
    with pytest.raises(InputError, match="valid predictors"):
        config.autopilot_config("kalman")


def test_the_sim_package_exports_the_chase_pieces():
    import curvitrack.sim as sim

    assert sim.ChaseWorld is ChaseWorld and sim.SensorSuite is SensorSuite
    assert sim.ChaseConfig is ChaseConfig and callable(sim.run_chase)
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        _ = sim.Nope
