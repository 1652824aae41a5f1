"""Timing helpers shared by the benchmarks: repeat a call, report medians and percentiles."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Timing:
    """Wall times [s] of repeated runs of one call."""

    samples: tuple[float, ...]

    @property
    def median(self) -> float:
        return float(np.median(self.samples))

    def percentile(self, q: float) -> float:
        return float(np.percentile(self.samples, q))

    @property
    def max(self) -> float:
        return float(np.max(self.samples))


def time_call(function: Callable[[], object], repeats: int, *, warmup: int = 1) -> Timing:
    """Run ``function`` ``warmup`` times untimed, then ``repeats`` times timed (perf_counter)."""
    for _ in range(warmup):
        function()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return Timing(tuple(samples))
