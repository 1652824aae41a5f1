"""``curvitrack bench mpc``: closed-loop solve times of the landing MPC, DAQP next to OSQP.

Scenario: a USV reference that moves like a boat on a figure-8 (a Lissajous 1:2 curve, heading
along the path, deck heave), followed at a fixed height and then landed on with J2 active. The
reference is built from the true future deck motion (a perfect predictor: this measures the
controller, not the predictor). The plant is the MPC's own model driven by the planned jerks for
one control period, so every problem is feasible and the violation measures the solver's accuracy.
At every step OSQP (default settings, warm started) solves the same state / reference / deck.
"""

from __future__ import annotations

import json
import math

import click
import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.control import LandingMPC, MPCConfig, reference_from_prediction


class MPCBenchmarkConfig(Config):
    """Scenario of the benchmark (chosen here to resemble the paper's 5 m/s figure-8 chase)."""

    steps: int = Field(1200, ge=1, description="closed-loop MPC steps")
    landing_fraction: float = Field(
        0.3, ge=0.0, le=1.0, description="last fraction of steps with J2 on, reference on the deck"
    )
    control_period_s: float = Field(0.05, gt=0.0, description="MPC period [s] (paper: >= 20 Hz)")
    figure8_size_m: float = Field(
        40.0, gt=0.0, description="figure-8 extent along x [m] (half width)"
    )
    lap_time_s: float = Field(60.0, gt=0.0, description="duration of one figure-8 lap [s]")
    heave_amplitude_m: float = Field(0.3, ge=0.0, description="deck heave amplitude [m]")
    heave_period_s: float = Field(
        5.0, gt=0.0, description="deck heave period [s] (VRX wave period, DESIGN.md)"
    )
    follow_height_m: float = Field(3.0, gt=0.0, description="following height above the deck [m]")
    constraints: str = Field("fast", description="MRS constraint set")


def deck_motion(config: MPCBenchmarkConfig, t: NDArray[np.float64]):
    """Deck positions (N, 3) [m], velocities (N, 3) [m/s] and headings (N,) [rad] at times t [s]."""
    w = 2.0 * math.pi / config.lap_time_s
    a = config.figure8_size_m
    wh = 2.0 * math.pi / config.heave_period_s
    h = config.heave_amplitude_m
    positions = np.stack(
        [a * np.sin(w * t), 0.5 * a * np.sin(2 * w * t), h * np.sin(wh * t)], axis=1
    )
    velocities = np.stack(
        [a * w * np.cos(w * t), a * w * np.cos(2 * w * t), h * wh * np.cos(wh * t)], axis=1
    )
    headings = np.arctan2(velocities[:, 1], velocities[:, 0])
    return positions, velocities, headings


def run(config: MPCBenchmarkConfig) -> dict[str, float]:
    """Run the closed loop; return timing and violation statistics (ms, SI units)."""
    daqp_mpc = LandingMPC(MPCConfig(constraints=config.constraints))
    osqp_mpc = LandingMPC(MPCConfig(constraints=config.constraints, solver="osqp"))
    cfg = daqp_mpc.config
    horizon = np.arange(1, cfg.prediction_horizon + 1) * cfg.dt_p
    period_steps = round(config.control_period_s / cfg.dt_p)
    landing_start = round(config.steps * (1.0 - config.landing_fraction))
    positions, velocities, headings = deck_motion(config, np.array([0.0]))
    state = np.zeros(12)
    state[[0, 3, 6, 9]] = [
        positions[0, 0] - 5.0,
        positions[0, 1] - 5.0,
        config.follow_height_m + 2.0,
        0.0,
    ]
    times = {"daqp": [], "osqp": []}
    violations = {"daqp": [], "osqp": []}
    statuses: dict[str, int] = {}
    first_input_gap = []
    for step in range(config.steps):
        t = step * config.control_period_s
        positions, velocities, headings = deck_motion(config, t + horizon)
        landing = step >= landing_start
        height = 0.0 if landing else config.follow_height_m
        reference = reference_from_prediction(positions, velocities, headings, height, cfg.dt_p)
        deck = (positions[:, 2], velocities[:, 2]) if landing else (None, None)
        result = daqp_mpc.solve(state, reference, *deck)
        other = osqp_mpc.solve(state, reference, *deck)
        for name, res in (("daqp", result), ("osqp", other)):
            times[name].append(res.solve_time_s)
            violations[name].append(res.max_violation)
        statuses[result.status] = statuses.get(result.status, 0) + 1
        first_input_gap.append(float(np.max(np.abs(result.inputs[0] - other.inputs[0]))))
        state = result.states[period_steps - 1]
    ms = {name: 1e3 * np.asarray(values) for name, values in times.items()}
    return {
        "steps": config.steps,
        "median_ms": float(np.median(ms["daqp"])),
        "p95_ms": float(np.percentile(ms["daqp"], 95)),
        "p99_ms": float(np.percentile(ms["daqp"], 99)),
        "max_ms": float(np.max(ms["daqp"])),
        "max_violation": float(np.max(violations["daqp"])),
        "osqp_median_ms": float(np.median(ms["osqp"])),
        "osqp_p99_ms": float(np.percentile(ms["osqp"], 99)),
        "osqp_max_violation": float(np.max(violations["osqp"])),
        "speedup_median": float(np.median(ms["osqp"]) / np.median(ms["daqp"])),
        "max_first_jerk_gap": float(np.max(first_input_gap)),
        "non_optimal_steps": int(config.steps - statuses.get("optimal", 0)),
    }


@click.command("mpc")
@click.option(
    "--steps",
    type=int,
    default=MPCBenchmarkConfig().steps,
    show_default=True,
    help="closed-loop steps",
)
@click.option("--json", "as_json", is_flag=True, help="print the statistics as JSON")
def mpc(steps: int, as_json: bool) -> None:
    """Landing MPC: closed-loop solve times (figure-8 chase, then landing with J2), DAQP vs OSQP."""
    from curvitrack.configbase import build_config

    stats = run(build_config(MPCBenchmarkConfig, {"steps": steps}, source="--steps"))
    if as_json:
        click.echo(json.dumps(stats, indent=2))
        return
    click.echo(
        f"landing MPC, {stats['steps']} closed-loop steps (figure-8 chase + landing with J2)"
    )
    click.echo(f"{'':18s}{'DAQP':>12s}{'OSQP default':>14s}")
    click.echo(f"{'median [ms]':18s}{stats['median_ms']:12.3f}{stats['osqp_median_ms']:14.3f}")
    click.echo(f"{'p95 [ms]':18s}{stats['p95_ms']:12.3f}")
    click.echo(f"{'p99 [ms]':18s}{stats['p99_ms']:12.3f}{stats['osqp_p99_ms']:14.3f}")
    click.echo(f"{'max [ms]':18s}{stats['max_ms']:12.3f}")
    click.echo(
        f"{'max violation':18s}{stats['max_violation']:12.2e}{stats['osqp_max_violation']:14.2e}"
    )
    click.echo(f"median speed-up DAQP over OSQP: {stats['speedup_median']:.1f}x")
    click.echo(f"largest first-jerk difference DAQP vs OSQP: {stats['max_first_jerk_gap']:.3g}")
    click.echo(f"steps not 'optimal': {stats['non_optimal_steps']}")
