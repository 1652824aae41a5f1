"""``curvitrack bench autopilot``: wall time of one :meth:`Autopilot.tick` (USV predictor, heave
predictor, mission, MPC), with and without a new marker detection in the tick, one core.

A synthetic deck turns on a circle and heaves sinusoidally; the UAV state is held above it with
its velocity (a perfect tracker), so the mission follows and every tick solves the MPC. After a
warm-up long enough for the heave predictor to identify its modes, ticks alternate between one
new AprilTag pose in the batch and none. ``--json`` prints ``{"tick_median_ms", "tick_p99_ms",
"with_detection": {...}, "without_detection": {...}}`` (milliseconds of wall time).
"""

from __future__ import annotations

import heapq
import json
import time
from typing import TypedDict

import click
import numpy as np
from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.control.warm_up import SyntheticDeck


class AutopilotBenchConfig(Config):
    """The synthetic deck and the timing schedule of the autopilot benchmark."""

    deck: SyntheticDeck = Field(
        default_factory=SyntheticDeck,
        description="the deck (control/warm_up.py; the warm-up flies it on a wider circle)",
    )
    follow_height_m: float = Field(3.1, gt=0.0, description="UAV origin above the deck [m]")
    control_rate_hz: float = Field(20.0, gt=0.0, description="tick rate [Hz]")
    warmup_s: float = Field(
        25.0,
        ge=0.0,
        description="untimed ticks first [s]: longer than the heave predictor's 20 s window, so "
        "its modes are identified and its KF runs in the timed ticks",
    )


class TickStats(TypedDict):
    """Median and 99th percentile of the tick time [ms]."""

    tick_median_ms: float
    tick_p99_ms: float


class AutopilotBenchResult(TickStats):
    """``bench autopilot``'s result: every tick, and the ticks with / without a detection."""

    with_detection: TickStats
    without_detection: TickStats
    ticks: int
    modes: list[str]
    heave_modes: int


def run(config: AutopilotBenchConfig, ticks: int) -> AutopilotBenchResult:
    """Time ``ticks`` ticks after the warm-up; medians and 99th percentiles [ms]."""
    from curvitrack.control.autopilot import Autopilot
    from curvitrack.sim.chase_config import ChaseConfig

    autopilot = Autopilot(ChaseConfig().autopilot_config("curvitrack"))
    period = 1.0 / config.control_rate_hz
    warmup = round(config.warmup_s / period)
    samples: dict[bool, list[float]] = {True: [], False: []}
    modes: set[str] = set()
    for k in range(warmup + ticks):
        t = k * period
        detected = k < warmup or k % 2 == 0
        batch = config.deck.measurements(t, ("apriltag",)) if detected else []
        state = config.deck.uav_state(t, config.follow_height_m)
        start = time.perf_counter()
        command = autopilot.tick(t, state, batch)
        elapsed = time.perf_counter() - start
        if k >= warmup:
            samples[detected].append(1e3 * elapsed)
            modes.add(command.mode.value)

    def stats(values: list[float]) -> TickStats:
        return {
            "tick_median_ms": float(np.median(values)),
            "tick_p99_ms": float(np.percentile(values, 99)),
        }

    every = samples[True] + samples[False]
    return {
        **stats(every),
        "with_detection": stats(samples[True]),
        "without_detection": stats(samples[False]),
        "ticks": len(every),
        "modes": sorted(modes),
        "heave_modes": len(autopilot.heave.frequencies) if autopilot.heave else 0,
    }


@click.command("autopilot")
@click.option("--ticks", type=int, default=400, show_default=True, help="Timed ticks.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def autopilot(ticks: int, as_json: bool) -> None:
    """Time Autopilot.tick with and without a new marker detection (circle, heaving deck)."""
    if ticks < 2:
        raise click.BadParameter("must be >= 2", param_hint="--ticks")
    result = run(AutopilotBenchConfig(), ticks)
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    w, wo = result["with_detection"], result["without_detection"]
    click.echo(
        f"autopilot tick ({result['ticks']} ticks, modes {', '.join(result['modes'])}): median "
        f"{result['tick_median_ms']:.2f} ms, p99 {result['tick_p99_ms']:.2f} ms; with a new "
        f"detection {w['tick_median_ms']:.2f} / {w['tick_p99_ms']:.2f} ms, without "
        f"{wo['tick_median_ms']:.2f} / {wo['tick_p99_ms']:.2f} ms (median / p99)"
    )


class FirstTicksResult(TypedDict):
    """``bench first-ticks``' result: the warm-up's time and the flight's slowest ticks."""

    warm_up_s: float | None
    slowest_ticks: list[tuple[float, float, str]]  # (wall [ms], tick time [s], mode)


def first_ticks(
    config: AutopilotBenchConfig, warm_up: bool, duration_s: float, landing_s: float
) -> FirstTicksResult:
    """A fresh autopilot's first flight on the benchmark's deck (a detection at every tick, a
    landing requested at ``landing_s``), after :meth:`Autopilot.warm_up` or without it: the
    warm-up's wall time [s] and the five slowest ticks."""
    from curvitrack.control.autopilot import Autopilot
    from curvitrack.sim.chase_config import ChaseConfig

    autopilot = Autopilot(ChaseConfig().autopilot_config("curvitrack"))
    warm_up_s = None
    if warm_up:
        start = time.perf_counter()
        autopilot.warm_up()
        warm_up_s = time.perf_counter() - start
    period = 1.0 / config.control_rate_hz
    slowest: list[tuple[float, float, str]] = []  # a min-heap of the five slowest ticks
    for k in range(round(duration_s / period)):
        t = k * period
        if k == round(landing_s / period):
            autopilot.request_landing()
        batch = config.deck.measurements(t, ("apriltag",))
        state = config.deck.uav_state(t, config.follow_height_m)
        start = time.perf_counter()
        command = autopilot.tick(t, state, batch)
        tick = (1e3 * (time.perf_counter() - start), t, command.mode.value)
        (heapq.heappush if len(slowest) < 5 else heapq.heappushpop)(slowest, tick)
    return {"warm_up_s": warm_up_s, "slowest_ticks": sorted(slowest, reverse=True)}


@click.command("first-ticks")
@click.option(
    "--warm-up/--no-warm-up", default=True, show_default=True, help="Autopilot.warm_up() first."
)
@click.option("--duration", type=float, default=40.0, show_default=True, help="Flight [s].")
@click.option("--landing", type=float, default=22.0, show_default=True, help="Landing request [s].")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def first_ticks_command(warm_up: bool, duration: float, landing: float, as_json: bool) -> None:
    """The slowest ticks of a fresh autopilot's first flight, with or without its warm-up (run
    it with NUMBA_CACHE_DIR set to an empty folder for a machine's first start)."""
    from curvitrack.configbase import require_finite

    require_finite("--duration", duration, positive=True)
    require_finite("--landing", landing, non_negative=True)
    result = first_ticks(AutopilotBenchConfig(), warm_up, duration, landing)
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    if result["warm_up_s"] is not None:
        click.echo(f"warm_up: {result['warm_up_s']:.2f} s")
    slowest = ", ".join(f"{ms:.1f} ms at {t:.2f} s ({m})" for ms, t, m in result["slowest_ticks"])
    click.echo(f"slowest ticks: {slowest}")
