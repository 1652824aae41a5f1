import math

import pytest

from curvitrack.studies.statistics import share_within, wilson_interval


def test_wilson_matches_textbook_value():
    # 25 of 50 at 95 %: p = 0.5, z = 1.95996; Wilson interval (0.3664, 0.6336).
    low, high = wilson_interval(25, 50)
    assert low == pytest.approx(0.3664, abs=1e-4) and high == pytest.approx(0.6336, abs=1e-4)


def test_wilson_edges_stay_in_unit_interval():
    low, high = wilson_interval(0, 10)
    assert low == 0.0 and 0.0 < high < 0.35
    low, high = wilson_interval(10, 10)
    assert high == 1.0 and 0.65 < low < 1.0
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_share_within():
    assert share_within([0.2, 0.6, 1.2, 0.5], 0.5) == 0.5
    assert math.isnan(share_within([], 1.0))
