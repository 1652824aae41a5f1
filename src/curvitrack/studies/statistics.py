"""Small statistics for the studies: binomial confidence intervals and distance summaries."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import norm


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (Wilson 1927), as (low, high) in [0, 1].

    Args:
        successes: number of successes, 0 <= successes <= trials.
        trials: number of independent trials (0 gives the uninformative (0, 1)).
        confidence: two-sided confidence level in (0, 1).
    """
    if trials < 0 or successes < 0 or successes > trials:
        raise ValueError(f"need 0 <= successes <= trials, got {successes} of {trials}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if trials == 0:
        return 0.0, 1.0
    z = float(norm.ppf(0.5 + confidence / 2.0))
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2.0 * trials)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / trials + z * z / (4.0 * trials * trials)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def share_within(distances: ArrayLike, limit: float) -> float:
    """Fraction of ``distances`` at most ``limit`` (NaN for an empty array)."""
    values = np.asarray(distances, dtype=float)
    if values.size == 0:
        return math.nan
    return float(np.mean(values <= limit))


def clopper_pearson_upper(events: int, trials: int, confidence: float = 0.95) -> float:
    """Exact one-sided upper confidence bound of a binomial rate (Clopper and Pearson 1934).

    The rate ``p`` with P(X <= events | p) = 1 - confidence, i.e. the ``confidence`` quantile of
    Beta(events + 1, trials - events); 1.0 when every trial is an event. With no event in n
    trials it is 1 - (1 - confidence)^(1/n): 0.6 % for n = 500, 0.1 % for n = 2995 (95 %).
    """
    if trials < 1 or events < 0 or events > trials:
        raise ValueError(f"need 0 <= events <= trials and trials >= 1, got {events} of {trials}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if events == trials:
        return 1.0
    from scipy.stats import beta

    return float(beta.ppf(confidence, events + 1, trials - events))
