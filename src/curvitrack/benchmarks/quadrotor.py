"""``curvitrack bench quadrotor``: cost of the simulated UAV (plant + MRS-like inner loop).

The UAV flies a circle (radius 5 m at 2 m/s, heading turning with it) on velocity references
sent at the MPC's rate; the median wall time of several runs is turned into milliseconds per
simulated second. The closed loop's target is a real-time factor of 20 (50 ms of wall time per
simulated second for everything, MPC and predictor included); the share of that budget the UAV
takes is printed. The rangefinder is timed separately per reading.
"""

from __future__ import annotations

import json
import math

import click

from curvitrack.benchmarks.timing import time_call
from curvitrack.sim.vehicle import VehicleStart

CLOSED_LOOP_BUDGET_MS = 1000.0 / 20.0  # [ms per simulated s] at the target real-time factor 20
CIRCLE_RADIUS = 5.0  # [m] the test circle of docs/quadrotor.md
CIRCLE_SPEED = 2.0  # [m/s]


@click.command("quadrotor")
@click.option("--duration", type=float, default=60.0, show_default=True, help="Simulated time [s].")
@click.option("--repeats", type=int, default=5, show_default=True, help="Timed runs.")
@click.option(
    "--reference-rate",
    type=float,
    default=20.0,
    show_default=True,
    help="Rate of the velocity references [Hz] (the MPC's rate).",
)
@click.option(
    "--constraints",
    "constraint_name",
    default="fast",
    show_default=True,
    help="MRS constraint set of the reference tracker.",
)
@click.option("--plant-dt", type=float, default=None, help="Plant step [s] (default: config).")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def quadrotor(
    duration: float,
    repeats: int,
    reference_rate: float,
    constraint_name: str,
    plant_dt: float | None,
    as_json: bool,
) -> None:
    """Time the simulated quadrotor and its inner loop; print ms per simulated second."""
    import numpy as np

    from curvitrack.configbase import build_config, require_finite
    from curvitrack.control.constraints import constraint_set
    from curvitrack.errors import InputError
    from curvitrack.sim.quadrotor_config import UAVSimConfig
    from curvitrack.sim.rangefinder import DeckPlate, Rangefinder
    from curvitrack.sim.uav_simulator import UAVSimulator

    require_finite("--duration", duration, positive=True)
    require_finite("--reference-rate", reference_rate, positive=True)
    if repeats < 1:
        raise click.BadParameter("must be >= 1", param_hint="--repeats")
    try:
        limits = constraint_set(constraint_name)
    except ValueError as error:
        raise InputError(f"--constraints: {error}") from None
    config = (
        UAVSimConfig()
        if plant_dt is None
        else build_config(UAVSimConfig, {"plant_dt": plant_dt}, source="--plant-dt")
    )
    omega = CIRCLE_SPEED / CIRCLE_RADIUS
    period = 1.0 / reference_rate
    steps = max(1, round(duration / period))

    def flight() -> None:
        sim = UAVSimulator(config, limits, VehicleStart.at((CIRCLE_RADIUS, 0.0, 5.0), math.pi / 2))
        for k in range(steps):
            t = k * period
            sim.command(
                t,
                (-CIRCLE_SPEED * math.sin(omega * t), CIRCLE_SPEED * math.cos(omega * t), 0.0),
                omega,
            )
            sim.advance(t + period)
            sim.mpc_state()

    timing = time_call(flight, repeats)
    simulated = steps * period
    ms_per_s = 1e3 * timing.median / simulated

    finder = Rangefinder(rng=np.random.default_rng(0))
    readings = 2000
    rotation = np.eye(3)

    def ranging() -> None:
        for _ in range(readings):
            # the plate is built per reading, as the chase builds it per tick
            deck = DeckPlate((0.0, 0.0, 1.0), (2.0, 2.0))
            finder.measure((0.3, 0.2, 5.0), rotation, 0.1, deck)

    range_timing = time_call(ranging, repeats)
    result = {
        "simulated_s": simulated,
        "median_s": timing.median,
        "max_s": timing.max,
        "ms_per_simulated_s": ms_per_s,
        "real_time_factor": simulated / timing.median,
        "share_of_closed_loop_budget": ms_per_s / CLOSED_LOOP_BUDGET_MS,
        "plant_dt_s": config.plant_dt,
        "us_per_plant_step": 1e6 * timing.median / (simulated / config.plant_dt),
        "rangefinder_us_per_reading": 1e6 * range_timing.median / readings,
        "repeats": repeats,
    }
    if as_json:
        click.echo(json.dumps(result))
        return
    click.echo(
        f"quadrotor: {simulated:.0f} s circle r {CIRCLE_RADIUS} m at {CIRCLE_SPEED} m/s, "
        f"references at {reference_rate:g} Hz, '{constraint_name}' set, plant step "
        f"{config.plant_dt * 1e3:g} ms, controller {config.controller.rate:g} Hz; "
        f"{repeats} runs"
    )
    click.echo(f"  plant + inner loop  median {timing.median:.3f} s  max {timing.max:.3f} s")
    click.echo(
        f"  per simulated s     {ms_per_s:.2f} ms ({result['us_per_plant_step']:.1f} us "
        f"per plant step)  real-time factor {result['real_time_factor']:.0f}"
    )
    click.echo(
        f"  share of the closed loop's budget ({CLOSED_LOOP_BUDGET_MS:.0f} ms per simulated "
        f"s at real-time factor 20): {100 * result['share_of_closed_loop_budget']:.0f} %"
    )
    click.echo(f"  rangefinder         {result['rangefinder_us_per_reading']:.1f} us per reading")
