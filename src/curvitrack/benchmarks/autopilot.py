"""``curvitrack bench autopilot``: wall time of one :meth:`Autopilot.tick` (USV predictor, heave
predictor, mission, MPC), with and without a new marker detection in the tick, one core.

A synthetic deck turns on a circle and heaves sinusoidally; the UAV state is held above it with
its velocity (a perfect tracker), so the mission follows and every tick solves the MPC. After a
warm-up long enough for the heave predictor to identify its modes, ticks alternate between one
new AprilTag pose in the batch and none. ``--json`` prints ``{"tick_median_ms", "tick_p99_ms",
"with_detection": {...}, "without_detection": {...}}`` (milliseconds of wall time).
"""

from __future__ import annotations

import json
import math
import time
from typing import TypedDict

import click
import numpy as np
from pydantic import Field

from curvitrack.configbase import Config


class AutopilotBenchConfig(Config):
    """The synthetic deck and the timing schedule of the autopilot benchmark."""

    deck_speed_m_s: float = Field(3.0, gt=0.0, description="deck speed on the circle [m/s]")
    turn_radius_m: float = Field(
        20.0, gt=0.0, description="circle radius [m] (yaw rate 0.15 rad/s at 3 m/s: a turn)"
    )
    heave_amplitude_m: float = Field(0.3, ge=0.0, description="deck heave amplitude [m]")
    heave_period_s: float = Field(5.0, gt=0.0, description="deck heave period [s] (VRX waves)")
    follow_height_m: float = Field(3.1, gt=0.0, description="UAV origin above the deck [m]")
    control_rate_hz: float = Field(20.0, gt=0.0, description="tick rate [Hz]")
    warmup_s: float = Field(
        25.0,
        ge=0.0,
        description="untimed ticks first [s]: longer than the heave predictor's 20 s window, so "
        "its modes are identified and its KF runs in the timed ticks",
    )


def _deck(config: AutopilotBenchConfig, t: float) -> tuple[float, ...]:
    """Deck x, y, z [m], heading [rad], vx, vy [m/s] at ``t`` [s]."""
    rate = config.deck_speed_m_s / config.turn_radius_m
    angle = rate * t
    r, v = config.turn_radius_m, config.deck_speed_m_s
    z = config.heave_amplitude_m * math.sin(2 * math.pi * t / config.heave_period_s)
    heading = angle + math.pi / 2
    return (
        r * math.cos(angle),
        r * math.sin(angle),
        z,
        heading,
        -v * math.sin(angle),
        (v * math.cos(angle)),
    )


def _uav_state(config: AutopilotBenchConfig, t: float):
    from curvitrack.control.uav_model import N_STATES
    from curvitrack.control.uav_model import UavState as S

    x, y, z, heading, vx, vy = _deck(config, t)
    state = np.zeros(N_STATES)
    state[[S.X, S.Y, S.Z, S.HEADING, S.VX, S.VY]] = (
        x, y, z + config.follow_height_m, heading, vx, vy,
    )  # fmt: skip
    return state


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
    from curvitrack.prediction.measurements import PoseMeasurement
    from curvitrack.sim.chase_config import ChaseConfig

    autopilot = Autopilot(ChaseConfig().autopilot_config("curvitrack"))
    period = 1.0 / config.control_rate_hz
    warmup = round(config.warmup_s / period)
    samples: dict[bool, list[float]] = {True: [], False: []}
    modes: set[str] = set()
    for k in range(warmup + ticks):
        t = k * period
        detected = k < warmup or k % 2 == 0
        batch = []
        if detected:
            x, y, z, heading, _, _ = _deck(config, t)
            batch.append(PoseMeasurement(t, x, y, z, heading, t_received=t))
        state = _uav_state(config, t)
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
