"""Compiled finiteness checks for the input validators (:mod:`curvitrack.compiled`).

``np.isfinite(x).all()`` costs ~1.5 us on a small array (a temporary and numpy's Python-level
``all``); the validators run on every tick, so they call :func:`first_non_finite` instead and
look for the bad index only when there is one.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from curvitrack.compiled import compiled


@compiled
def first_non_finite(values: NDArray[np.float64]) -> int:
    """Flat (row-major) index of the first NaN or infinite entry of ``values``; -1 if none."""
    index = 0
    for value in values.flat:
        if not math.isfinite(value):
            return index
        index += 1
    return -1
