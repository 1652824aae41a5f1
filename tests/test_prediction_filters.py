"""Predictors on analytic motions generated here (circles, lines) with seeded noise."""

import math

import numpy as np
import pytest

from curvitrack.errors import InputError
from curvitrack.geometry import angle_difference, wrap_to_pi
from curvitrack.prediction.base import NON_FINITE, NOT_INCREASING, OUTLIER
from curvitrack.prediction.config import CurviTrackConfig, Ukf3dConfig, UkfVesselModel
from curvitrack.prediction.curvitrack_lkf import CurviTrack
from curvitrack.prediction.kalman import constant_velocity_pose_covariance
from curvitrack.prediction.lkf12 import Lkf12
from curvitrack.prediction.measurements import (
    ImuMeasurement,
    PoseMeasurement,
    PositionMeasurement,
    arrival_time,
)
from curvitrack.prediction.ukf3d import Ukf3d, _cholesky

RADIUS, RATE = 20.0, 0.2  # 4 m/s on a 20 m circle, counter-clockwise
RATE_HZ = 30.0


def circle(t):
    """Pose on the circle at time t: starts at the origin heading east."""
    angle = RATE * t
    return RADIUS * math.sin(angle), RADIUS - RADIUS * math.cos(angle), float(wrap_to_pi(angle))


def feed_circle(predictor, duration, rng, noise=0.01, start=0.0):
    for t in np.arange(start, start + duration, 1.0 / RATE_HZ):
        x, y, h = circle(t)
        predictor.update(
            PoseMeasurement(
                float(t),
                x + rng.normal(0, noise),
                y + rng.normal(0, noise),
                0.0,
                h + rng.normal(0, 0.02),
            )
        )


def mean_error_on_circle(predictor, horizon, seed=1):
    rng = np.random.default_rng(seed)
    feed_circle(predictor, 15.0, rng)
    errors = []
    for t in np.arange(15.0, 45.0, 1.0 / RATE_HZ):
        x, y, h = circle(t)
        predictor.update(
            PoseMeasurement(float(t), x + rng.normal(0, 0.01), y + rng.normal(0, 0.01), 0.0, h)
        )
        p = predictor.predict([horizon])
        tx, ty, _ = circle(t + horizon)
        errors.append(math.hypot(p.pose[0, 0] - tx, p.pose[0, 1] - ty))
    return float(np.mean(errors))


def test_curvitrack_predicts_a_circle_far_better_than_straight_lines():
    curvi = mean_error_on_circle(CurviTrack(CurviTrackConfig(lateral_drag_per_s=10.0)), 2.0)
    straight = mean_error_on_circle(Lkf12(), 2.0)
    # A straight line from a 20 m circle at 4 m/s misses by ~r (1 - cos) ~ 1.6 m after 2 s.
    assert straight > 1.0
    assert curvi < 0.3 * straight


def test_ukf_with_vessel_model_follows_a_steady_turn():
    assert mean_error_on_circle(Ukf3d(), 1.0) < 0.3


@pytest.mark.parametrize("cls", [CurviTrack, Lkf12, Ukf3d])
def test_straight_line_is_predicted_by_all(cls):
    predictor = cls()
    for t in np.arange(0.0, 20.0, 1.0 / RATE_HZ):
        predictor.update(PoseMeasurement(float(t), 2.0 * t, -1.0 * t, 0.0, math.atan2(-1.0, 2.0)))
    p = predictor.predict([1.0, 2.0])
    t_end = predictor.t
    np.testing.assert_allclose(p.pose[:, 0], 2.0 * (t_end + np.array([1.0, 2.0])), atol=0.1)
    np.testing.assert_allclose(p.pose[:, 1], -1.0 * (t_end + np.array([1.0, 2.0])), atol=0.1)
    assert np.all(p.std_xy()[1] > p.std_xy()[0])


@pytest.mark.parametrize("cls", [CurviTrack, Lkf12, Ukf3d])
def test_heading_wraps_without_a_jump_over_ten_circles(cls):
    predictor = cls()
    rng = np.random.default_rng(3)
    period = 2 * math.pi / RATE
    worst_heading, worst_rate = 0.0, 0.0
    for t in np.arange(0.0, 10 * period, 1.0 / RATE_HZ):
        x, y, h = circle(t)
        assert predictor.update(
            PoseMeasurement(float(t), x, y, 0.0, h + rng.normal(0, 0.01))
        ).accepted
        if t > 10.0:
            state = predictor.state
            heading_row, rate_row = (
                (3, 7) if cls is CurviTrack else ((5, 11) if cls is Lkf12 else (2, 5))
            )
            worst_heading = max(worst_heading, abs(angle_difference(state[heading_row], h)))
            worst_rate = max(worst_rate, abs(state[rate_row] - RATE))
            assert -math.pi <= state[heading_row] < math.pi
    P = predictor.covariance
    np.testing.assert_allclose(P, P.T, rtol=0, atol=1e-12 * np.abs(P).max())
    assert worst_heading < 0.05
    assert worst_rate < 0.15  # a wrap jump would show as ~2 pi x 30 Hz = 190 rad/s
    assert predictor.rejections.total() == 0


def test_nan_and_time_order_are_rejected_with_the_state_untouched():
    predictor = CurviTrack()
    feed_circle(predictor, 3.0, np.random.default_rng(0))
    state, covariance, t = predictor.state, predictor.covariance, predictor.t
    for bad in (
        PoseMeasurement(t + 0.03, math.nan, 0.0, 0.0, 0.0),
        PoseMeasurement(t + 0.03, 0.0, math.inf, 0.0, 0.0),
        PoseMeasurement(t, *circle(t)[:2], 0.0, circle(t)[2]),
        PoseMeasurement(t - 1.0, *circle(t - 1.0)[:2], 0.0, circle(t - 1.0)[2]),
    ):
        result = predictor.update(bad)
        assert not result.accepted
        np.testing.assert_array_equal(predictor.state, state)
        np.testing.assert_array_equal(predictor.covariance, covariance)
    assert predictor.rejections[NON_FINITE] == 2
    assert predictor.rejections[NOT_INCREASING] == 2


def test_outliers_beyond_the_gate_are_rejected_and_counted():
    predictor = CurviTrack()
    feed_circle(predictor, 5.0, np.random.default_rng(0))
    state = predictor.state
    t = predictor.t + 1.0 / RATE_HZ
    x, y, h = circle(t)
    for wrong in (
        PoseMeasurement(t, x, y, 0.0, h + math.radians(40)),
        PoseMeasurement(t + 0.01, x + 3.0, y, 0.0, h),
    ):
        result = predictor.update(wrong)
        assert result == (False, OUTLIER) or (not result.accepted and result.reason == OUTLIER)
    np.testing.assert_array_equal(predictor.state, state)
    assert predictor.rejections[OUTLIER] == 2
    x, y, h = circle(t + 0.02)
    assert predictor.update(PoseMeasurement(t + 0.02, x, y, 0.0, h)).accepted


def test_a_gap_grows_the_covariance_and_a_long_gap_reinitialises():
    predictor = CurviTrack()
    rng = np.random.default_rng(0)
    feed_circle(predictor, 5.0, rng)
    before = predictor.predict([0.0, 3.0])
    assert np.all(np.isfinite(before.pose)) and np.all(np.isfinite(before.covariance))
    assert before.std_xy()[1, 0] > 5 * before.std_xy()[0, 0]
    # 3 s without a measurement (shorter than reinit_gap_s): the filter is tracking again within
    # a second, by its update or, if the turn during the gap was gated out, by re-acquiring.
    start = predictor.t + 3.0
    feed_circle(predictor, 1.0, rng, start=start)
    x, y, _ = circle(predictor.t)
    assert math.hypot(predictor.state[0] - x, predictor.state[1] - y) < 0.1
    reinitialised = predictor.reinitialisations
    t = predictor.t + predictor.config.reinit_gap_s + 1.0
    assert predictor.update(PoseMeasurement(t, 100.0, 100.0, 0.0, 0.0)).accepted
    assert predictor.reinitialisations == reinitialised + 1
    np.testing.assert_allclose(predictor.state[:4], [100.0, 100.0, 0.0, 0.0])
    assert np.all(np.isfinite(predictor.predict([1.0, 2.0]).pose))


def test_predictions_for_the_past_or_negative_horizons_are_errors():
    predictor = CurviTrack()
    with pytest.raises(InputError, match="no state yet"):
        predictor.predict([1.0])
    feed_circle(predictor, 2.0, np.random.default_rng(0))
    with pytest.raises(InputError, match="negative"):
        predictor.predict([1.0, -0.5])
    with pytest.raises(InputError, match="before the filter time"):
        predictor.predict_at([predictor.t - 0.1])
    with pytest.raises(InputError, match="not finite"):
        predictor.predict([math.nan])


def test_a_late_measurement_is_sorted_in_by_replay():
    """A delayed GNSS fix fed in arrival order gives the state of feeding it in time order."""
    rng = np.random.default_rng(5)
    poses = []
    for t in np.arange(0.0, 4.0, 1.0 / RATE_HZ):
        x, y, h = circle(t)
        poses.append(PoseMeasurement(float(t), x + rng.normal(0, 0.01), y, 0.0, h))
    late_t = poses[100].t + 0.01
    fix = PositionMeasurement(late_t, *circle(late_t)[:2], 0.0, t_received=late_t + 0.15)
    by_stamp = sorted([*poses, fix], key=lambda m: m.t)
    by_arrival = sorted([*poses, fix], key=arrival_time)
    assert by_stamp != by_arrival
    states = []
    for order in (by_stamp, by_arrival):
        predictor = Lkf12()
        assert all(predictor.update(m).accepted for m in order)
        states.append(predictor.state)
    np.testing.assert_allclose(states[1], states[0], atol=1e-9)


def test_baselines_fuse_all_four_sensors():
    for cls in (Lkf12, Ukf3d):
        predictor = cls()
        for t in np.arange(0.0, 5.0, 0.1):
            x, y, h = circle(t)
            assert predictor.update(PoseMeasurement(float(t), x, y, 0.0, h)).accepted
            assert predictor.update(
                PoseMeasurement(float(t) + 0.01, x, y, 0.0, h, "uvdar")
            ).accepted
            assert predictor.update(PositionMeasurement(float(t) + 0.02, x, y, 0.0)).accepted
            assert predictor.update(
                ImuMeasurement(float(t) + 0.03, 0.0, 0.0, h, 0.0, 0.0, RATE)
            ).accepted


def test_curvitrack_refuses_sensors_it_does_not_use():
    with pytest.raises(ValueError, match="pose sensors only"):
        CurviTrackConfig(sensors=("apriltag", "gnss"))
    with pytest.raises(InputError, match="not configured for sensor 'gnss'"):
        CurviTrack().update(PositionMeasurement(0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="positive definite"):
        CurviTrackConfig(velocity_heading_rate_correlation=-0.75)


def test_closed_form_forecast_matches_iterating_the_model():
    predictor = CurviTrack(CurviTrackConfig(lateral_drag_per_s=3.0))
    feed_circle(predictor, 6.0, np.random.default_rng(2))
    # Give the estimate some sideslip so that the drag input matters.
    predictor._x = predictor._x + np.array([0, 0, 0, 0.2, 0, 0, 0, 0])
    x, P = predictor.state, predictor.covariance
    step = predictor.config.prediction_step_s
    A, Q = predictor._transition(step)
    for _ in range(150):
        x = predictor._mean_step(x, A, step)
        P = A @ P @ A.T + Q
    p = predictor.predict([1.5])
    np.testing.assert_allclose(p.pose[0, :2], x[:2], atol=1e-9)
    np.testing.assert_allclose(p.velocity[0, :2], x[4:6], atol=1e-9)
    np.testing.assert_allclose(p.covariance[0], P[:4, :4], rtol=1e-9, atol=1e-12)


def test_constant_velocity_covariance_closed_form():
    rng = np.random.default_rng(0)
    L = rng.normal(size=(4, 4))
    P = L @ L.T + np.eye(4)
    Q = np.diag([0.1, 0.2, 0.3, 0.4])
    A = np.eye(4)
    A[:2, 2:] = 0.05 * np.eye(2)
    iterated, Pk = [], P
    for _ in range(7):
        iterated.append(Pk[:2, :2])
        Pk = A @ Pk @ A.T + Q
    iterated.append(Pk[:2, :2])
    closed = constant_velocity_pose_covariance(
        P[:2, :2], P[:2, 2:], P[2:, 2:], Q[:2, :2], Q[2:, 2:], 0.05, np.arange(8)
    )
    np.testing.assert_allclose(closed, np.array(iterated), rtol=1e-12)


def test_lkf12_forecast_matches_iterating_the_model():
    predictor = Lkf12()
    feed_circle(predictor, 4.0, np.random.default_rng(3))
    x, P = predictor.state, predictor.covariance
    step = predictor.config.prediction_step_s
    A, Q = predictor._transition(step)
    for _ in range(150):
        x, P = A @ x, A @ P @ A.T + Q
    p = predictor.predict([1.5])
    rows = list(predictor.pose_rows)
    np.testing.assert_allclose(p.pose[0, :3], x[rows[:3]], atol=1e-9)
    np.testing.assert_allclose(p.velocity[0], x[[row + 6 for row in rows]], atol=1e-12)
    np.testing.assert_allclose(p.covariance[0], P[np.ix_(rows, rows)], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("cls", [CurviTrack, Lkf12, Ukf3d])
def test_horizons_are_validated(cls):
    predictor = cls()
    feed_circle(predictor, 1.0, np.random.default_rng(0))
    for bad in ([1.0, math.inf], [-math.inf], [math.nan, 1.0]):
        with pytest.raises(InputError, match="not finite"):
            predictor.predict(bad)
    with pytest.raises(InputError, match="horizon 1 is negative"):
        predictor.predict([0.5, -1e-3])
    for shape_error in ([], [[1.0, 2.0]]):
        with pytest.raises(InputError, match="non-empty 1-D"):
            predictor.predict(shape_error)
    assert predictor.predict(1.0).pose.shape == (1, 4)


def test_ukf_model_is_the_documented_fossen_model():
    """The vectorised derivative against the module docstring's equations, row by row, with
    added mass and quadratic damping (zero in the defaults) so that every term counts."""
    vessel = UkfVesselModel(
        added_mass_surge=20.0,
        added_mass_sway=90.0,
        added_mass_yaw=60.0,
        damping_sway_quadratic=30.0,
        damping_yaw_quadratic=150.0,
    )
    ukf = Ukf3d(Ukf3dConfig(vessel=vessel))
    X = 3.0 * np.random.default_rng(4).normal(size=(15, 31))
    _, _, psi, u, v, r, fx, fy, fn, z, roll, pitch, w, p, q = X
    m11 = vessel.mass + vessel.added_mass_surge
    m22 = vessel.mass + vessel.added_mass_sway
    m33 = vessel.yaw_inertia + vessel.added_mass_yaw
    d_u = vessel.damping_surge + vessel.damping_surge_quadratic * abs(u)
    d_v = vessel.damping_sway + vessel.damping_sway_quadratic * abs(v)
    d_r = vessel.damping_yaw + vessel.damping_yaw_quadratic * abs(r)
    expected = np.array([
        u * np.cos(psi) - v * np.sin(psi),
        u * np.sin(psi) + v * np.cos(psi),
        r,
        (fx + m22 * v * r - d_u * u) / m11,
        (fy - m11 * u * r - d_v * v) / m22,
        (fn - (m22 - m11) * u * v - d_r * r) / m33,
        0 * fx, 0 * fy, 0 * fn,
        w, p, q,
        -(vessel.heave_stiffness * z + vessel.heave_damping * w) / vessel.mass,
        -(vessel.roll_stiffness * roll + vessel.roll_damping * p) / vessel.roll_inertia,
        -(vessel.pitch_stiffness * pitch + vessel.pitch_damping * q) / vessel.pitch_inertia,
    ])  # fmt: skip
    np.testing.assert_allclose(ukf._derivative(X), expected, rtol=1e-12, atol=1e-12)


def test_ukf_cholesky_survives_a_covariance_that_rounding_made_singular():
    P = np.ones((3, 3))  # positive semi-definite, not definite
    root = _cholesky(P)
    np.testing.assert_array_equal(root, np.tril(root))
    np.testing.assert_allclose(root @ root.T, P, atol=1e-8)
    with pytest.raises(np.linalg.LinAlgError):
        _cholesky(-np.eye(3))
