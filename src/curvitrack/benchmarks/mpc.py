"""``curvitrack bench mpc``: closed-loop solve times of the landing MPC, DAQP next to OSQP.

Scenario: a USV reference that moves like a boat on a figure-8 (a Lissajous 1:2 curve, heading
along the path, deck heave), followed at a fixed height and then landed on with J2 active. The
reference is built from the true future deck motion (a perfect predictor: this measures the
controller, not the predictor). The plant is the MPC's own model driven by the planned jerks for
one control period, so every problem is feasible and the violation measures the solver's accuracy.

The plant follows the default MPC (DAQP, per-axis split). At every step three more instances solve
the same problem: OSQP (default settings, warm started) on the condensed QP as one problem and on
the per-axis split, and DAQP on the condensed QP. They get the same state, reference and deck, and
the DAQP solution as their previous solution (the input-change anchor u_{-1} and J2's heights).
Times are whole ``LandingMPC.solve`` calls (validation, QP set-up and solve, rollout); the
``*qp_median_ms`` keys are the part inside the QP solver (``MPCResult.qp_time_s``: data update and
solve), which compares the solvers without the Python work that every solver shares.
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
    solver_time_limit_s: float = Field(
        1.0,
        gt=0.0,
        description="QP time limit of every solver [s]: generous, so that times are measured, "
        "not capped (cold condensed solves can pass the MPC's default 20 ms on a busy machine)",
    )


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


#: The solvers compared: name -> (solver, split_axes); the first one drives the plant.
SOLVERS = {
    "daqp": ("daqp", True),
    "osqp": ("osqp", False),
    "osqp_split": ("osqp", True),
    "daqp_condensed": ("daqp", False),
}


def run(config: MPCBenchmarkConfig) -> dict[str, float]:
    """Run the closed loop; return timing and violation statistics (ms, SI units).

    Keys without a solver prefix are the plant's MPC (DAQP split); ``osqp_*`` is OSQP on the
    condensed QP, ``osqp_split_*`` OSQP per axis, ``daqp_condensed_*`` DAQP on the condensed QP.
    ``*_max_first_jerk_gap`` is the largest difference of the first jerks to DAQP split [m/s^3].
    """
    mpcs = {
        name: LandingMPC(
            MPCConfig(
                constraints=config.constraints,
                solver=solver,
                split_axes=split,
                solver_time_limit_s=config.solver_time_limit_s,
            )
        )
        for name, (solver, split) in SOLVERS.items()
    }
    plant_mpc = mpcs["daqp"]
    cfg = plant_mpc.config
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
    times: dict[str, list[float]] = {name: [] for name in SOLVERS}
    qp_times: dict[str, list[float]] = {name: [] for name in SOLVERS}
    violations: dict[str, list[float]] = {name: [] for name in SOLVERS}
    gaps: dict[str, list[float]] = {name: [] for name in SOLVERS}
    non_optimal = dict.fromkeys(SOLVERS, 0)
    for step in range(config.steps):
        t = step * config.control_period_s
        positions, velocities, headings = deck_motion(config, t + horizon)
        landing = step >= landing_start
        height = 0.0 if landing else config.follow_height_m
        reference = reference_from_prediction(positions, velocities, headings, height, cfg.dt_p)
        deck = (positions[:, 2], velocities[:, 2]) if landing else (None, None)
        results = {name: mpc.solve(state, reference, *deck) for name, mpc in mpcs.items()}
        plant = results["daqp"]
        for name, result in results.items():
            times[name].append(result.solve_time_s)
            qp_times[name].append(result.qp_time_s)
            violations[name].append(result.max_violation)
            gaps[name].append(float(np.max(np.abs(result.inputs[0] - plant.inputs[0]))))
            non_optimal[name] += result.status != "optimal"
        # The plant's MPC resets after a fallback: its next problem starts from zero inputs.
        anchor = np.zeros_like(plant.inputs) if plant.is_fallback else plant.inputs
        for mpc in mpcs.values():
            if mpc is not plant_mpc:
                mpc.set_previous_solution(anchor)
        state = plant.states[period_steps - 1]
    ms = {name: 1e3 * np.asarray(values) for name, values in times.items()}
    median = {name: float(np.median(values)) for name, values in ms.items()}
    qp_median = {name: 1e3 * float(np.median(values)) for name, values in qp_times.items()}
    stats: dict[str, float] = {
        "steps": config.steps,
        "median_ms": median["daqp"],
        "p95_ms": float(np.percentile(ms["daqp"], 95)),
        "p99_ms": float(np.percentile(ms["daqp"], 99)),
        "max_ms": float(np.max(ms["daqp"])),
        "max_violation": float(np.max(violations["daqp"])),
        "landing_median_ms": float(np.median(ms["daqp"][landing_start:])),
        "non_optimal_steps": non_optimal["daqp"],
        "qp_median_ms": qp_median["daqp"],
    }
    for name in SOLVERS:
        if name != "daqp":
            stats[f"{name}_median_ms"] = median[name]
            stats[f"{name}_qp_median_ms"] = qp_median[name]
            stats[f"{name}_p99_ms"] = float(np.percentile(ms[name], 99))
            stats[f"{name}_max_violation"] = float(np.max(violations[name]))
            stats[f"{name}_max_first_jerk_gap"] = float(np.max(gaps[name]))
            stats[f"{name}_non_optimal_steps"] = non_optimal[name]
    stats["speedup_median"] = median["osqp"] / median["daqp"]
    stats["speedup_split_median"] = median["osqp_split"] / median["daqp"]
    stats["qp_speedup_median"] = qp_median["osqp"] / qp_median["daqp"]
    return stats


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
    """Landing MPC: closed-loop solve times (figure-8 chase, then landing with J2); DAQP split
    next to OSQP (condensed and split) and DAQP condensed."""
    from curvitrack.configbase import build_config

    stats = run(build_config(MPCBenchmarkConfig, {"steps": steps}, source="--steps"))
    if as_json:
        click.echo(json.dumps(stats, indent=2))
        return
    click.echo(
        f"landing MPC, {stats['steps']} closed-loop steps (figure-8 chase + landing with J2), "
        "every solver on the same problems"
    )
    columns = {
        "": "DAQP split",
        "osqp_": "OSQP condensed",
        "osqp_split_": "OSQP split",
        "daqp_condensed_": "DAQP condensed",
    }
    click.echo(f"{'':22s}" + "".join(f"{title:>16s}" for title in columns.values()))
    for label, key, fmt in (
        ("median [ms]", "median_ms", ".3f"),
        ("  of it in the QP", "qp_median_ms", ".3f"),
        ("p99 [ms]", "p99_ms", ".3f"),
        ("max violation", "max_violation", ".2e"),
        ("max first-jerk gap", "max_first_jerk_gap", ".2e"),
        ("steps not 'optimal'", "non_optimal_steps", "d"),
    ):
        cells = [stats.get(prefix + key) for prefix in columns]
        click.echo(
            f"{label:22s}"
            + "".join("{:>16s}".format("-" if v is None else format(v, fmt)) for v in cells)
        )
    click.echo(
        f"DAQP split: p95 {stats['p95_ms']:.3f} ms, max {stats['max_ms']:.3f} ms, landing-phase "
        f"median {stats['landing_median_ms']:.3f} ms"
    )
    click.echo(
        f"median speed-up of DAQP split over OSQP condensed: {stats['speedup_median']:.1f}x, "
        f"over OSQP split: {stats['speedup_split_median']:.1f}x; "
        f"time inside the QP solvers: {stats['qp_speedup_median']:.1f}x"
    )
