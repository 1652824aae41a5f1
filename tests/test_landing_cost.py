import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from curvitrack.configbase import build_config
from curvitrack.control import LandingCostConfig, landing_cost, landing_weight
from curvitrack.errors import InputError


def paper_sigmoid(h: float, h_d: float = 1.1) -> float:
    """The paper's f, written out literally (eq. 10, argument = height above the deck)."""
    if h >= 0.16:
        return 1.0 / (1.0 + math.exp(-(h - h_d) / -0.15))
    return 1.0 / (1.0 + math.exp((h - 0.1) / -0.01))


@given(st.floats(-0.5, 5.0, allow_nan=False))
def test_weight_equals_the_papers_sigmoid(h):
    assert landing_weight(h, LandingCostConfig()) == pytest.approx(paper_sigmoid(h), abs=1e-12)


def test_weight_shape_of_the_waiting_region():
    config = LandingCostConfig()
    heights = np.array([0.0, 0.05, 0.3, 0.6, 1.1, 2.0, 4.0])
    f = landing_weight(heights, config)
    assert f[0] < 1e-4 and f[1] < 0.01  # at touchdown: J1 only
    assert f[2] > 0.99 and f[3] > 0.95  # inside the waiting region: match the deck's vz
    assert f[4] == pytest.approx(0.5)  # h_d is the sigmoid's midpoint
    assert f[5] < 0.01 and f[6] < 1e-8  # far above: J2 off
    just_below, just_above = landing_weight(np.array([0.16 - 1e-9, 0.16]), config)
    assert abs(just_above - just_below) < 1e-2  # the two branches nearly meet at the switch


def test_landing_cost_value():
    config = LandingCostConfig()
    heights = np.array([0.5, 0.5, 3.0])
    uav_vz = np.array([-0.5, 0.0, 1.0])
    deck_vz = np.array([0.2, 0.2, 0.2])
    expected = 1200.0 * sum(
        paper_sigmoid(h) * (d - u) ** 2 for h, u, d in zip(heights, uav_vz, deck_vz, strict=True)
    )
    assert landing_cost(heights, uav_vz, deck_vz, config) == pytest.approx(expected)


def test_bad_landing_config_names_the_field():
    with pytest.raises(InputError, match="h_d"):
        build_config(LandingCostConfig, {"h_d": -1.0})
    with pytest.raises(InputError, match="alpha"):
        build_config(LandingCostConfig, {"alpha": 3.0})
