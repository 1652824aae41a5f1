"""The UAV's localisation error and the marker seen through it (curvitrack.sim.localisation)."""

import math

import numpy as np
import pytest

from curvitrack.configbase import build_config
from curvitrack.errors import InputError
from curvitrack.sim.chase_config import ChaseConfig
from curvitrack.sim.chase_world import ChaseWorld
from curvitrack.sim.closed_loop import run_chase
from curvitrack.sim.localisation import (
    LocalisationError,
    LocalisationErrorConfig,
    gauss_markov_series,
    seen_through_estimate,
)
from curvitrack.sim.sensors import simulate_sensors
from curvitrack.sim.world import simulate_vessel

VRX_RUNG = LocalisationErrorConfig(position_sigma=0.2, attitude_sigma_deg=0.3)


def test_gauss_markov_series_has_its_std_and_time_constant():
    rng = np.random.default_rng(0)
    dt, tau = 0.1, 5.0
    e = gauss_markov_series(0.2, tau, 400_000, dt, rng)
    assert e.std(axis=0) == pytest.approx([0.2] * 3, rel=0.05)
    lag = round(tau / dt)
    for axis in range(3):
        corr = np.corrcoef(e[:-lag, axis], e[lag:, axis])[0, 1]
        assert corr == pytest.approx(math.exp(-1.0), abs=0.05)


def test_stepped_process_has_the_same_statistics():
    error = LocalisationError(LocalisationErrorConfig(position_sigma=0.5, position_tau=2.0), 1)
    samples = []
    for _ in range(100_000):
        error.advance(0.05)
        samples.append(error.position.copy())
    assert np.std(samples, axis=0) == pytest.approx([0.5] * 3, rel=0.1)
    assert np.all(error.attitude == 0.0)


def test_marker_seen_through_the_estimate_is_the_rotated_camera_ray():
    marker = np.array([[3.0, -1.0, 0.2]])
    camera = np.array([[2.0, 0.5, 4.2]])
    e_p = np.array([[0.1, -0.2, 0.05]])
    delta = np.array([[0.01, -0.02, 0.03]])
    seen, heading = seen_through_estimate(marker, np.array([0.5]), camera, e_p, delta)
    # exact: camera + e_p + R(delta) (marker - camera), R(delta) the rotation about delta
    angle = np.linalg.norm(delta)
    k = delta[0] / angle
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    rotation = np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew
    expected = camera[0] + e_p[0] + rotation @ (marker[0] - camera[0])
    np.testing.assert_allclose(seen[0], expected, atol=1e-12)
    # small angles: p_m + e_p + delta x d
    approx = marker[0] + e_p[0] + np.cross(delta[0], marker[0] - camera[0])
    np.testing.assert_allclose(seen[0], approx, atol=0.5 * angle**2 * 4.5)  # 2nd order
    assert heading[0] == pytest.approx(0.53)
    # a 0.3 deg roll error 4 m above the marker moves it 2 cm sideways
    tilt = np.array([[math.radians(0.3), 0.0, 0.0]])
    above = marker + np.array([[0.0, 0.0, 4.0]])
    seen, _ = seen_through_estimate(marker, np.zeros(1), above, np.zeros((1, 3)), tilt)
    assert abs(seen[0, 1] - marker[0, 1]) == pytest.approx(4.0 * math.radians(0.3), rel=1e-4)


def test_offline_camera_logs_share_one_error_and_keep_the_detections():
    truth = simulate_vessel("figure8", "wamv", 1.3, 40.0, 2)
    exact = simulate_sensors(truth, seed=2)
    seen = simulate_sensors(truth, seed=2, localisation=VRX_RUNG)
    off = simulate_sensors(truth, seed=2, localisation=LocalisationErrorConfig())
    for name in ("apriltag", "uvdar"):
        assert np.array_equal(exact[name].x, off[name].x)
        np.testing.assert_array_equal(exact[name].t, seen[name].t)
        shift = seen[name].x - exact[name].x
        assert 0.02 < np.std(shift) < 0.6  # sigma 0.2 m, one slowly wandering draw
    # the same UAV estimate: at the common sample times a position error shifts both alike
    position_only = LocalisationErrorConfig(position_sigma=0.2)
    seen = simulate_sensors(truth, seed=2, localisation=position_only)
    common, ia, iu = np.intersect1d(exact["apriltag"].t, exact["uvdar"].t, return_indices=True)
    assert len(common) > 100
    shift_a = seen["apriltag"].x[ia] - exact["apriltag"].x[ia]
    shift_u = seen["uvdar"].x[iu] - exact["uvdar"].x[iu]
    np.testing.assert_allclose(shift_a, shift_u, atol=1e-9)
    np.testing.assert_array_equal(seen["gnss"].columns["x"], exact["gnss"].columns["x"])


def test_the_chase_acts_on_the_estimated_state():
    config = ChaseConfig(scenario="straight", duration=4.0, localisation=VRX_RUNG)
    world = ChaseWorld(config, seed=5)
    truth, estimate = world.uav.mpc_state(), world.estimated_uav_state()
    np.testing.assert_allclose(estimate[:3] - truth[:3], world.localisation.position)
    np.testing.assert_allclose(estimate[4:], truth[4:])
    plain = ChaseWorld(config.model_copy(update={"localisation": LocalisationErrorConfig()}), 5)
    assert plain.localisation is None
    assert np.array_equal(plain.estimated_uav_state(), plain.uav.mpc_state())
    run = run_chase(config, "curvitrack", seed=5)
    assert run.measurements > 0 and not run.failures


def test_bad_localisation_values_name_the_field():
    with pytest.raises(InputError, match="position_sigma"):
        build_config(LocalisationErrorConfig, {"position_sigma": -0.1})
    with pytest.raises(InputError, match="attitude_sigma_deg"):
        build_config(LocalisationErrorConfig, {"attitude_sigma_deg": float("nan")})
