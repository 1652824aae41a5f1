"""Heave predictor on a synthetic two-sine deck motion generated here."""

import copy
import math

import numpy as np
import pytest

from curvitrack.errors import InputError
from curvitrack.prediction.base import NON_FINITE, NOT_INCREASING, OUTLIER
from curvitrack.prediction.config import HeaveConfig
from curvitrack.prediction.heave import HeavePredictor

MODES = ((0.30, 0.20, 0.4), (0.10, 0.33, -1.0))  # amplitude [m], frequency [Hz], phase [rad]


def deck(t):
    z = sum(a * np.sin(2 * np.pi * f * t + p) for a, f, p in MODES)
    vz = sum(a * 2 * np.pi * f * np.cos(2 * np.pi * f * t + p) for a, f, p in MODES)
    return z, vz


def test_recovers_a_two_sine_deck_motion():
    rng = np.random.default_rng(4)
    # the mode model alone (Gupta et al. 2022): the nowcast adds ~1 cm of noise at 1 s on a deck
    # the modes hold exactly (measured 0.030 against 0.019 m)
    predictor = HeavePredictor(HeaveConfig(measurement_std=0.02, nowcast_window_s=0.0))
    errors, rate_errors, stds = [], [], []
    for t in np.arange(0.0, 60.0, 0.1):
        z, _ = deck(t)
        assert predictor.update(float(t), float(z + rng.normal(0, 0.02))).accepted
        if t > 30.0:
            p = predictor.predict([1.0, 2.0])
            truth, truth_rate = deck(p.t)
            errors.append(np.abs(p.z - truth))
            rate_errors.append(np.abs(p.vz - truth_rate))
            stds.append(p.z_std)
    np.testing.assert_allclose(
        np.sort(predictor.frequencies) / (2 * np.pi), [0.20, 0.33], atol=0.01
    )
    errors, rate_errors = np.array(errors), np.array(rate_errors)
    # The motion spans +-0.4 m; a hold-the-last-value predictor would be off by ~0.3 m at 2 s.
    assert errors.mean(axis=0).max() < 0.03
    assert rate_errors.mean(axis=0).max() < 0.05
    assert np.all(np.isfinite(stds))


def test_bad_samples_are_rejected_and_the_past_refused():
    predictor = HeavePredictor()
    with pytest.raises(InputError):
        predictor.predict([1.0])
    assert predictor.update(0.0, 0.1).accepted
    assert predictor.update(0.1, math.nan).reason == NON_FINITE
    assert predictor.update(0.1, 0.1).accepted
    assert predictor.update(0.1, 0.2).reason == NOT_INCREASING
    assert predictor.rejections[NON_FINITE] == 1
    with pytest.raises(InputError):
        predictor.predict([-1.0])
    p = predictor.predict([0.5])  # too little data for modes: holds the mean, finite
    assert np.isfinite(p.z[0]) and p.vz[0] == 0.0


def test_modes_are_identified_from_a_camera_clock_whose_window_never_spans_exactly_20_s():
    # 30 Hz frames stamped by accumulating 1/30 s: the 20 s window's span stays just below 20 s
    predictor, t = HeavePredictor(), 0.0
    while t < 25.0:
        predictor.update(t, float(deck(t)[0]))
        t += 1.0 / 30.0
    span = predictor.t - predictor._window()[0][0]
    assert span < predictor.config.window_s
    np.testing.assert_allclose(
        np.sort(predictor.frequencies) / (2 * np.pi), [0.20, 0.33], atol=0.02
    )


def two_sine_logs(duration=60.0, rate=30.0, noise=0.005, seed=5):
    """A truth log (with vz) and a noisy pose log of a deck on a straight line, heaving."""
    from curvitrack.io.poselog import PoseLog

    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / rate)
    z, vz = deck(t)
    x = 3.0 * t
    truth = PoseLog(t, x, np.zeros_like(t), z, np.zeros_like(t), extras={"vz": vz})
    poses = PoseLog(t, x, np.zeros_like(t), z + rng.normal(0, noise, len(t)), np.zeros_like(t))
    return truth, poses


def test_heave_forecasts_are_scored_against_the_truth():
    from curvitrack.prediction.config import HeaveConfig
    from curvitrack.studies.heave_forecast import CURVITRACK_Z, score_heave_forecasts

    truth, poses = two_sine_logs()
    horizons = np.array([0.05, 1.0])
    scores = score_heave_forecasts(truth, poses, {"heave": HeaveConfig()}, horizons)
    heave, own = scores["heave"], scores[CURVITRACK_Z]
    assert heave.count == own.count > 500  # a tick every 0.05 s after the 25 s warm-up
    # on a deck of two sines the mode model wins at 1 s, where constant vertical velocity drifts
    assert heave.z[1] < 0.05 < own.z[1]
    assert heave.vz[1] < 0.1 < own.vz[1]
    assert np.all(np.isfinite([*heave.z, *heave.vz, *own.z, *own.vz]))


def test_heave_scoring_needs_a_truth_with_vz_and_something_to_score():
    from curvitrack.io.poselog import PoseLog
    from curvitrack.prediction.config import HeaveConfig
    from curvitrack.studies.heave_forecast import score_heave_forecasts

    truth, poses = two_sine_logs(duration=20.0)
    bare = PoseLog(truth.t, truth.x, truth.y, truth.z, truth.heading)
    configs, horizons = {"heave": HeaveConfig()}, np.array([1.0])
    with pytest.raises(InputError, match="no vz column"):
        score_heave_forecasts(bare, poses, configs, horizons)
    with pytest.raises(InputError, match="warm-up"):
        score_heave_forecasts(truth, poses, configs, horizons, warmup=25.0)


def test_the_nowcast_follows_a_broadband_deck_that_the_modes_do_not_hold():
    rng = np.random.default_rng(8)
    frequencies = rng.uniform(0.12, 0.5, 40)  # [Hz]: a broadband sea of 40 components
    amplitudes, phases = rng.rayleigh(0.02, 40), rng.uniform(0, 2 * np.pi, 40)

    def broadband(t):
        arg = 2 * np.pi * np.multiply.outer(t, frequencies) + phases
        return (amplitudes * np.sin(arg)).sum(-1), (amplitudes * 2 * np.pi * frequencies
                                                     * np.cos(arg)).sum(-1)  # fmt: skip

    configs = {"modes": HeaveConfig(nowcast_window_s=0.0), "nowcast": HeaveConfig()}
    errors = {}
    for name, config in configs.items():
        predictor, rate_errors = HeavePredictor(config), []
        for t in np.arange(0.0, 90.0, 1 / 30):
            z, _ = broadband(t)
            predictor.update(float(t), float(z + rng.normal(0, 0.005)))
            if t > 30.0:
                p = predictor.predict([0.05, 0.25])
                rate_errors.append(np.abs(p.vz - broadband(p.t)[1]))
        errors[name] = np.mean(rate_errors, axis=0)
    # measured: 0.036 against 0.097 m/s at 0.05 s, 0.074 against 0.109 m/s at 0.25 s
    assert errors["nowcast"][0] < 0.5 * errors["modes"][0], errors
    assert errors["nowcast"][1] < errors["modes"][1], errors


def test_what_predict_keeps_between_calls_follows_every_sample():
    # predict keeps the held mean / std and the nowcast's line until the next sample: after each
    # sample the prediction equals one computed from scratch (a copy that forgot them), before
    # the modes are identified and after
    rng = np.random.default_rng(9)
    predictor = HeavePredictor()
    horizons = np.linspace(0.0, 1.0, 11)
    held_seen = modes_seen = False
    for t in np.arange(0.0, 40.0, 1 / 30):
        z, _ = deck(t)
        predictor.update(float(t), float(z + rng.normal(0, 0.01)))
        first, again = predictor.predict(horizons), predictor.predict(horizons + 0.02)
        scratch = copy.deepcopy(predictor)
        scratch._held, scratch._line_fitted = None, False
        for kept, h in ((first, horizons), (again, horizons + 0.02)):
            computed = scratch.predict(h)
            assert np.array_equal(kept.z, computed.z) and np.array_equal(kept.vz, computed.vz)
        held_seen |= predictor._fit is None
        modes_seen |= predictor._fit is not None and predictor._line_fitted
    assert held_seen and modes_seen


def test_a_rejected_outlier_changes_nothing():
    # spikes of 3 m on a deck of +-0.4 m are gated out once the modes are identified; the
    # predictor then predicts exactly as a twin that was given only the accepted samples
    rng = np.random.default_rng(5)
    predictor, twin = HeavePredictor(), HeavePredictor()
    horizons = np.array([0.0, 0.5, 1.0, 2.0])
    for k, t in enumerate(np.arange(0.0, 60.0, 0.1)):
        z = float(deck(t)[0] + rng.normal(0, 0.01))
        spike = t > 30.0 and k % 7 == 0
        result = predictor.update(float(t), z + 3.0 if spike else z)
        if result.accepted:
            assert twin.update(float(t), z + 3.0 if spike else z).accepted
        else:
            assert spike and result.reason == OUTLIER
        ours, theirs = predictor.predict(t + horizons), twin.predict(t + horizons)
        assert np.array_equal(ours.z, theirs.z) and np.array_equal(ours.z_std, theirs.z_std)
    assert predictor.rejections[OUTLIER] >= 40
