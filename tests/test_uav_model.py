import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from curvitrack.control import TripleIntegratorModel, axis_matrices
from curvitrack.control.condensed import build_axis_prediction

finite = st.floats(-50.0, 50.0, allow_nan=False)


def test_matrices_are_the_papers_kronecker_products():
    dt = 0.01
    model = TripleIntegratorModel(dt)
    d_axis, e_axis = axis_matrices(dt)
    assert model.D.shape == (12, 12) and model.E.shape == (12, 4)
    for axis in range(4):
        block = slice(3 * axis, 3 * axis + 3)
        np.testing.assert_array_equal(model.D[block, block], d_axis)
        np.testing.assert_array_equal(model.E[block, axis], e_axis)
    off_diagonal = model.D.copy()
    for axis in range(4):
        off_diagonal[3 * axis : 3 * axis + 3, 3 * axis : 3 * axis + 3] = 0.0
    assert not off_diagonal.any()
    np.testing.assert_allclose(e_axis, [dt**3 / 6, dt**2 / 2, dt])


@given(arrays(float, 12, elements=finite), arrays(float, 4, elements=finite))
def test_rollout_with_constant_jerk_matches_kinematics(state, jerk):
    model = TripleIntegratorModel(0.01)
    states = model.rollout(state, jerk[None, :], 100)
    t = 1.0
    for axis in range(4):
        p, v, a = state[3 * axis : 3 * axis + 3]
        j = jerk[axis]
        expected = [p + v * t + a * t**2 / 2 + j * t**3 / 6, v + a * t + j * t**2 / 2, a + j * t]
        np.testing.assert_allclose(
            states[-1, 3 * axis : 3 * axis + 3], expected, rtol=1e-9, atol=1e-8
        )


@settings(max_examples=30)
@given(arrays(float, 3, elements=finite), arrays(float, 40, elements=finite))
def test_condensed_prediction_equals_rollout_with_held_last_input(s0, jerks):
    prediction = build_axis_prediction(0.01, 100, 40)
    model = TripleIntegratorModel(0.01)
    state = np.zeros(12)
    state[6:9] = s0
    inputs = np.zeros((40, 4))
    inputs[:, 2] = jerks
    rolled = model.rollout(state, inputs, 100)[:, 6:9]
    condensed = np.einsum("mij,j->mi", prediction.phi, s0) + np.einsum(
        "mij,j->mi", prediction.gamma, jerks
    )
    np.testing.assert_allclose(condensed, rolled, rtol=1e-10, atol=1e-9)


def test_rollout_holds_last_input_after_the_given_ones():
    model = TripleIntegratorModel(0.01)
    inputs = np.zeros((3, 4))
    inputs[-1] = [1.0, -2.0, 3.0, 0.5]
    states = model.rollout(np.zeros(12), inputs, 20)
    acceleration_steps = np.diff(states[2:, 2::3], axis=0)
    np.testing.assert_allclose(acceleration_steps, np.tile(inputs[-1] * 0.01, (17, 1)), atol=1e-15)


def test_bad_model_input_is_rejected():
    with pytest.raises(ValueError, match="dt"):
        TripleIntegratorModel(0.0)
    with pytest.raises(ValueError, match="dt"):
        axis_matrices(float("nan"))
    with pytest.raises(ValueError, match="inputs"):
        TripleIntegratorModel(0.01).rollout(np.zeros(12), np.zeros((5, 3)), 10)
    with pytest.raises(ValueError, match="control_horizon"):
        build_axis_prediction(0.01, 10, 20)
