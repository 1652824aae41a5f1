import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from curvitrack.geometry import (
    angle_difference,
    body_to_world_xy,
    euler_zyx_from_rotation,
    heading_from_nautical_deg,
    rotation_zyx,
    unwrap_headings,
    world_to_body_xy,
    wrap_to_pi,
)

angles = st.floats(-100.0, 100.0, allow_nan=False)


@given(angles)
def test_wrap_to_pi_range_and_equivalence(a):
    w = wrap_to_pi(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_wrap_to_pi_edges_and_arrays():
    assert wrap_to_pi(math.pi) == -math.pi
    np.testing.assert_allclose(
        wrap_to_pi(np.array([0.0, 3 * math.pi, -3 * math.pi])), [0, -math.pi, -math.pi]
    )
    assert math.isclose(angle_difference(math.pi - 0.1, -math.pi + 0.1), -0.2, abs_tol=1e-12)
    unwrapped = unwrap_headings(math.pi - 0.1, [-math.pi + 0.1, math.pi - 0.2, -math.pi + 0.3])
    np.testing.assert_allclose(unwrapped, [math.pi + 0.1, math.pi - 0.2, math.pi + 0.3])


def test_nautical_heading_conversion():
    assert math.isclose(heading_from_nautical_deg(0.0), math.pi / 2)  # north
    assert math.isclose(heading_from_nautical_deg(90.0), 0.0, abs_tol=1e-12)  # east
    assert math.isclose(heading_from_nautical_deg(180.0), -math.pi / 2)  # south


@given(angles, st.floats(-5, 5), st.floats(-5, 5))
def test_body_world_round_trip(h, u, v):
    x, y = body_to_world_xy(h, u, v)
    u2, v2 = world_to_body_xy(h, x, y)
    assert math.isclose(u, u2, abs_tol=1e-9) and math.isclose(v, v2, abs_tol=1e-9)


@given(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), st.floats(-3.1, 3.1))
def test_euler_round_trip(r, p, y):
    rr, pp, yy = euler_zyx_from_rotation(rotation_zyx(r, p, y))
    np.testing.assert_allclose([rr, pp, yy], [r, p, y], atol=1e-9)


@pytest.mark.parametrize("scale", [1e-3, 0.5, 2.0, 4.0, 50.0])
def test_unwrap_into_out_matches_the_wrap_formula(scale):
    # steps of every size: a continuous sequence (every step below 3 rad) comes back exactly as
    # it is; otherwise the values are the formula's exactly (start + running sum of wrap_to_pi
    # of the steps)
    rng = np.random.default_rng(7)
    headings = rng.normal(0.0, scale, 100).cumsum()
    start = float(headings[0] + rng.normal(0.0, min(scale, 1.0)))
    steps = np.diff(headings, prepend=start)
    continuous = bool(np.abs(steps).max() < 3.0)
    expected = headings.copy() if continuous else start + wrap_to_pi(steps).cumsum()
    np.testing.assert_allclose(expected, start + wrap_to_pi(steps).cumsum(), atol=1e-9)
    assert np.array_equal(unwrap_headings(start, headings), expected)
    out = headings.copy()
    returned = unwrap_headings(start, out, out=out)  # in place
    assert returned is out and np.array_equal(out, expected)
    strided = np.zeros((100, 3))
    strided[:, 1] = headings
    unwrap_headings(start, strided[:, 1], out=strided[:, 1])
    assert np.array_equal(strided[:, 1], expected)


def test_unwrap_shifts_a_continuous_sequence_that_starts_a_turn_away():
    headings = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(unwrap_headings(2 * math.pi, headings), headings + 2 * math.pi)


def test_unwrap_of_nothing_and_of_nan():
    assert unwrap_headings(0.0, []).shape == (0,)
    assert np.isnan(unwrap_headings(0.0, [math.nan, 1.0])).all()
