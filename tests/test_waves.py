"""The VRX-style wave field and the deck's vertical motion."""

import math

import numpy as np
import pytest

from curvitrack.errors import InputError
from curvitrack.sim.waves import SEA_STATES, WaveConfig, WaveField, pierson_moskowitz, sea_state


def test_components_follow_vrx_pms_sampling():
    """w_n = w_p 1.5^n, a_n = gain sqrt(2 S(w_n) dw_n) with VRX's bin widths (Wavefield.cc)."""
    cfg = WaveConfig(gain=0.6)
    field = WaveField(cfg, seed=3)
    wp = 2 * math.pi / 5.0
    omega = wp * 1.5 ** np.array([-1.0, 0.0, 1.0])
    widths = wp * np.array([1 - 1 / 1.5, (1.5 - 1 / 1.5) / 2, 1.5 - 1])
    spectrum = 0.0081 * 9.81**2 / omega**5 * np.exp(-1.25 * (wp / omega) ** 4)
    np.testing.assert_allclose(field.omega, omega)
    np.testing.assert_allclose(field.amplitude, 0.6 * np.sqrt(2 * spectrum * widths))
    np.testing.assert_allclose(field.wavenumber, omega**2 / 9.81)  # deep water dispersion
    # the spectrum peaks at w_p
    grid = np.linspace(0.5, 3.0, 2001)
    assert grid[np.argmax(pierson_moskowitz(grid, wp, 0.0081, 9.81))] == pytest.approx(wp, abs=2e-3)


def test_heave_spectrum_peaks_at_the_component_frequencies():
    field = WaveField(sea_state("rough"), seed=11)
    dt = 0.05
    t = np.arange(0.0, 2000.0, dt)
    z = field.deck_motion(t, 0.0, 0.0, 0.0).z
    spectrum = np.abs(np.fft.rfft(z * np.hanning(len(z))))
    freqs = np.fft.rfftfreq(len(z), dt)
    peaks = [
        i
        for i in range(1, len(spectrum) - 1)
        if spectrum[i] > spectrum[i - 1] and spectrum[i] >= spectrum[i + 1]
    ]
    top3 = sorted(sorted(peaks, key=lambda i: spectrum[i])[-3:])
    np.testing.assert_allclose(freqs[top3], field.omega / (2 * math.pi), atol=2 / (len(z) * dt))
    # the middle (peak-period) component is the strongest, as in the PM spectrum
    assert spectrum[top3[1]] == max(spectrum[top3])


def test_ramp_in_and_amplitude_bound():
    field = WaveField(sea_state("rough"), seed=2)
    t = np.linspace(0.0, 60.0, 3001)
    z = field.elevation(t)
    assert z[0] == 0.0
    assert np.all(np.abs(z) <= (1 - np.exp(-t / 2.0)) * field.amplitude.sum() + 1e-12)
    assert np.max(np.abs(z[t > 20])) > 0.5 * field.amplitude.max()


def test_vz_is_the_derivative_of_z_along_a_moving_hull():
    field = WaveField(sea_state("rough"), seed=5)
    t = np.arange(0.0, 60.0, 0.001)
    x, y = 4.0 * t, 10 * np.sin(0.1 * t)
    vx, vy = np.full_like(t, 4.0), np.cos(0.1 * t)
    deck = field.deck_motion(t, x, y, 0.3, vx, vy)
    numeric = np.gradient(deck.z, t)
    assert np.max(np.abs(numeric[5:-5] - deck.vz[5:-5])) < 1e-4
    # moving at 4 m/s changes the encountered heave rate: vz differs from the partial derivative
    fixed = field.deck_motion(t, x, y, 0.3).vz
    assert np.max(np.abs(fixed - deck.vz)) > 0.05


def test_roll_and_pitch_signs_follow_the_surface_slope():
    """Body x forward, y left: pitch > 0 is nose down, so a surface rising ahead gives pitch < 0;
    roll > 0 is left side up, so a surface rising to the left gives roll > 0."""
    cfg = WaveConfig(gain=0.6, components=1, direction=0.0)
    field = WaveField(cfg, seed=0)
    t, h = 30.0, 1e-4
    for x in np.linspace(0.0, 30.0, 13):
        slope_x = (field.elevation(t, x + h, 0.0) - field.elevation(t, x - h, 0.0)) / (2 * h)
        facing_east = field.deck_motion(t, x, 0.0, 0.0)
        facing_north = field.deck_motion(t, x, 0.0, math.pi / 2)  # east is to the right
        assert facing_east.pitch[0] == pytest.approx(-math.atan(slope_x), abs=1e-6)
        assert facing_east.roll[0] == pytest.approx(0.0, abs=1e-12)
        assert facing_north.roll[0] == pytest.approx(-math.atan(slope_x), abs=1e-6)


def test_seeds_and_sea_states():
    a = WaveField(sea_state("vrx-task"), seed=1).elevation(np.arange(0, 50, 0.1))
    b = WaveField(sea_state("vrx-task"), seed=1).elevation(np.arange(0, 50, 0.1))
    c = WaveField(sea_state("vrx-task"), seed=2).elevation(np.arange(0, 50, 0.1))
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-3
    assert np.all(WaveField(sea_state("calm"), seed=1).elevation(np.arange(0, 50, 0.1)) == 0.0)
    gains = [SEA_STATES[name].config.gain for name in ("calm", "vrx-task", "moderate", "rough")]
    assert gains == sorted(gains)
    with pytest.raises(InputError, match="valid sea states: calm, vrx-task, moderate, rough"):
        sea_state("stormy")
    with pytest.raises(InputError, match="must be finite"):
        WaveField().deck_motion([0.0, 1.0], [0.0, float("nan")], 0.0, 0.0)


def test_scalar_deck_state_and_elevation_equal_the_vectorised_ones():
    field = WaveField(sea_state("rough"), seed=9)
    rng = np.random.default_rng(0)
    for t, x, y, h, vx, vy in zip(*(rng.uniform(-5, 50, 20) for _ in range(6)), strict=True):
        vector = field.deck_motion(t, x, y, h, vx, vy)
        scalar = field.deck_state(t, x, y, h, vx, vy)
        expected = (vector.z[0], vector.vz[0], vector.roll[0], vector.pitch[0])
        assert scalar == pytest.approx(expected, abs=1e-12)
        elevation = float(field.elevation(t, x, y))
        assert field.elevation_at(t, x, y) == pytest.approx(elevation, abs=1e-12)
