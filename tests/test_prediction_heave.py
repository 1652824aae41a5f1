"""Heave predictor on a synthetic two-sine deck motion generated here."""

import math

import numpy as np
import pytest

from curvitrack.errors import InputError
from curvitrack.prediction.base import NON_FINITE, NOT_INCREASING
from curvitrack.prediction.heave import HeavePredictor

MODES = ((0.30, 0.20, 0.4), (0.10, 0.33, -1.0))  # amplitude [m], frequency [Hz], phase [rad]


def deck(t):
    z = sum(a * np.sin(2 * np.pi * f * t + p) for a, f, p in MODES)
    vz = sum(a * 2 * np.pi * f * np.cos(2 * np.pi * f * t + p) for a, f, p in MODES)
    return z, vz


def test_recovers_a_two_sine_deck_motion():
    rng = np.random.default_rng(4)
    predictor = HeavePredictor()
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
