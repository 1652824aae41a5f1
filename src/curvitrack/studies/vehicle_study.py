"""``curvitrack study vehicles``: the autopilot on the vehicles people fly.

For each simulated vehicle interface (docs/simulator.md, "Vehicle interfaces") at each nominal
response time and each deck speed, the chase study's attempts (the triangle with 120 deg turns,
the UAV following when the landing is requested at a random time:
:mod:`curvitrack.studies.chase_study`) on the ``vrx`` rung, with CurviTrack. A **cell** is one
(interface, response time): its vehicle is configured so that its velocity responds with that
nominal time constant,

- ``velocity-lag``: the lag itself (x and y; z keeps its own);
- ``px4-velocity``: PX4's horizontal velocity P gain ``MPC_XY_VEL_P_ACC`` = 1 / tau;
- ``mrs``: the tracker's velocity gain ``acceleration_gain / 4`` = 1 / tau
  (:class:`~curvitrack.sim.quadrotor_config.TrackerConfig`);

then **identified as a user would**: a step test of that vehicle
(:func:`~curvitrack.sim.step_test.measure_response_times`) gives the equivalent first-order
lags the autopilot is told (``velocity-lag``: the lag exactly), and the autopilot flies its
default loop (``tracking.start = "plan"``, also on ``mrs``, whose chase default is the paper's
loop). Per cell and speed:

- ``median_follow_m``, ``p95_follow_m``: the horizontal UAV-deck distance over the FOLLOW ticks
  after ``settle_time`` of each attempt;
- ``landings``: attempts whose first landing succeeded (the chase study's ``success``), of
  ``attempts``; ``crashed``: attempts with the gear in the water;
- ``max_limit_excess``: the largest amount by which a command broke the vehicle's limits, over
  every tick of every attempt: speed beyond the bound [m/s] or change between ticks beyond the
  acceleration bound times the tick [m/s] (0: none; the autopilot's limiter keeps it at 0).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Unpack

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, field_validator

from curvitrack.configbase import Config, build_config, merge_values
from curvitrack.control.mission_config import VehicleLimits
from curvitrack.errors import InputError
from curvitrack.io.markdown import markdown_table
from curvitrack.sim.chase_config import ChaseConfig, vehicle_limits
from curvitrack.sim.chase_log import ChaseResult
from curvitrack.sim.closed_loop import run_chase
from curvitrack.sim.conditions import conditions
from curvitrack.sim.step_test import measure_response_times
from curvitrack.sim.vehicle_config import VEHICLE_INTERFACES
from curvitrack.studies.chase_study import ChaseStudyConfig, check_study, classify
from curvitrack.studies.engine import Attempt
from curvitrack.studies.ladder import chase_values
from curvitrack.studies.session import StudyOptions, study_session

#: the interfaces of the study (the simulated ones; rotorpy is the optional cross-check)
STUDY_INTERFACES = ("mrs", "velocity-lag", "px4-velocity")
METHOD = "curvitrack"


class VehicleStudyConfig(Config):
    """The grid of the vehicle study and its attempts (module docstring)."""

    interfaces: tuple[str, ...] = Field(
        STUDY_INTERFACES, description="vehicle interfaces (ChaseConfig.vehicle_interface)"
    )
    response_times: tuple[float, ...] = Field(
        (0.05, 0.1, 0.2, 0.3, 0.45, 0.6),
        description="nominal horizontal response times [s] (module docstring); PX4's default "
        "horizontal velocity gain 1.8 1/s is ~0.55 s, ArduPilot's ~0.5 s",
    )
    speeds: tuple[float, ...] = Field((2.0, 3.0, 4.0, 5.0), description="deck speeds [m/s]")
    attempts: int = Field(10, ge=1, description="attempts per cell and speed")
    seed: int = Field(0, ge=0, description="base seed; attempt i runs with seed + i")
    rung: str = Field("vrx", description="the ladder's rung (docs/simulator.md)")
    settle_time: float = Field(
        5.0,
        ge=0.0,
        description="follow distances count from this long after each attempt's start [s]",
    )
    study: ChaseStudyConfig = Field(
        default_factory=ChaseStudyConfig,
        description="the chase study whose attempts run in each cell (its speed, methods, "
        "attempts and rung are set by this study)",
    )

    @field_validator("interfaces")
    @classmethod
    def _interfaces(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        unknown = [name for name in value if name not in VEHICLE_INTERFACES]
        if unknown or not value:
            valid = ", ".join(VEHICLE_INTERFACES)
            raise ValueError(f"unknown {unknown or 'empty'}; valid: {valid}")
        return tuple(dict.fromkeys(value))

    @field_validator("response_times", "speeds")
    @classmethod
    def _positive(cls, value: tuple[float, ...]) -> tuple[float, ...]:
        if not value or any(not (math.isfinite(v) and v > 0.0) for v in value):
            raise ValueError(f"need positive numbers, got {value}")
        return tuple(dict.fromkeys(value))


def cell_values(interface: str, tau: float) -> dict[str, Any]:
    """The ChaseConfig fields that give ``interface``'s vehicle the nominal horizontal response
    time ``tau`` [s] (module docstring)."""
    if interface == "velocity-lag":
        return {"velocity_lag": {"horizontal_time_constant": tau}}
    if interface == "px4-velocity":
        return {"px4_velocity": {"xy_vel_p_acc": 1.0 / tau}}
    if interface == "mrs":
        return {"uav": {"tracker": {"acceleration_gain": 4.0 / tau}}}
    raise InputError(f"the vehicle study has no response-time setting for {interface!r}")


def told_values(interface: str, chase: ChaseConfig) -> dict[str, Any]:
    """The ChaseConfig fields that tell the autopilot the response of ``chase``'s vehicle as a
    step test identifies it (``velocity-lag``: configured exactly, nothing to measure)."""
    if interface == "velocity-lag":
        return {}
    horizontal, vertical = measure_response_times(chase)
    if interface == "px4-velocity":
        return {
            "px4_velocity": {
                "horizontal_response_time": horizontal,
                "vertical_response_time": vertical,
            }
        }
    return {"mrs": {"horizontal_response_time": horizontal}}


@dataclass(frozen=True)
class Cell:
    """One (interface, nominal response time) and the study config of its attempts at one
    speed; ``told`` is what the autopilot is told of the vehicle."""

    interface: str
    tau: float
    speed: float
    study: ChaseStudyConfig
    told: VehicleLimits


def build_cells(config: VehicleStudyConfig) -> list[Cell]:
    """Every cell of the grid at every speed, its vehicle identified once per cell."""
    rung = chase_values(conditions(config.rung))
    base = merge_values(config.study.model_dump(), rung)
    cells = []
    for interface in config.interfaces:
        for tau in config.response_times:
            vehicle = merge_values(
                cell_values(interface, tau),
                {"vehicle_interface": interface, "tracking": {"start": "plan"}},
            )
            chase = build_config(
                ChaseConfig, merge_values(base["chase"], vehicle), source="vehicle study"
            )
            told = merge_values(vehicle, told_values(interface, chase))
            for speed in config.speeds:
                values = merge_values(
                    base,
                    {"attempts": config.attempts, "seed": config.seed, "methods": [METHOD],
                     "chase": {**told, "speed": speed}},
                )  # fmt: skip
                study = build_config(ChaseStudyConfig, values, source="vehicle study")
                limits = vehicle_limits(study.chase_config(0.0, METHOD))
                cells.append(Cell(interface, tau, speed, study, limits))
    return cells


@dataclass(frozen=True)
class VehicleAttempt:
    """What the study keeps of one attempt (module docstring)."""

    outcome: str
    follow_distances: NDArray[np.float64]
    limit_excess: float


def limit_excess(result: ChaseResult, limits: VehicleLimits) -> float:
    """The largest excess [m/s] of a command over the vehicle's speed bounds, or of a change
    between consecutive commands over the acceleration bounds times the time between them
    (0 when none)."""
    command, t = result.command, result.t
    if len(t) == 0:
        return 0.0
    horizontal = np.hypot(command[:, 0], command[:, 1]) - limits.max_horizontal_speed
    vertical = np.abs(command[:, 2]) - limits.max_vertical_speed
    worst = max(float(horizontal.max()), float(vertical.max()), 0.0)
    if len(t) > 1:
        dt = np.diff(t)
        change = np.diff(command[:, :3], axis=0)
        h_change = np.hypot(change[:, 0], change[:, 1]) - limits.max_horizontal_acceleration * dt
        v_change = np.abs(change[:, 2]) - limits.max_vertical_acceleration * dt
        worst = max(worst, float(h_change.max()), float(v_change.max()))
    return worst if worst > 1e-9 else 0.0


def run_vehicle_attempt(cell: Cell, index: int, settle_time: float) -> VehicleAttempt:
    """Attempt ``index`` of ``cell`` (the chase study's attempt of CurviTrack)."""
    study = cell.study
    landing_time = study.landing_time(index)
    result = run_chase(study.chase_config(landing_time, METHOD), METHOD, study.seed + index)
    follow = np.fromiter((m == "follow" for m in result.mode), bool, len(result.mode))
    settled = result.t >= settle_time
    return VehicleAttempt(
        outcome=classify(result),
        follow_distances=result.distance[follow & settled],
        limit_excess=limit_excess(result, cell.told),
    )


def attempt_key(cell: Cell, index: int) -> str:
    return f"{cell.interface}/{cell.tau:g}s/{cell.speed:g}ms/{index:05d}"


def describe(payload: VehicleAttempt) -> tuple[str, dict[str, Any]]:
    """The store's outcome and metrics columns of one attempt."""
    distances = payload.follow_distances
    return payload.outcome, {
        "follow_samples": int(distances.size),
        "median_follow_m": float(np.median(distances)) if distances.size else None,
        "limit_excess": payload.limit_excess,
    }


@dataclass(frozen=True)
class CellSummary:
    """The study's numbers of one cell at one speed (module docstring)."""

    interface: str
    tau: float
    speed: float
    told_horizontal: float
    told_vertical: float
    median_follow_m: float
    p95_follow_m: float
    landings: int
    attempts: int
    crashed: int
    max_limit_excess: float

    def as_json(self) -> dict[str, Any]:
        return {
            "median_follow_m": self.median_follow_m,
            "p95_follow_m": self.p95_follow_m,
            "landings": self.landings,
            "attempts": self.attempts,
            "crashed": self.crashed,
            "max_limit_excess": self.max_limit_excess,
            "told_horizontal_response_time_s": self.told_horizontal,
            "told_vertical_response_time_s": self.told_vertical,
        }


def summarise(cell: Cell, attempts: list[VehicleAttempt]) -> CellSummary:
    distances = np.concatenate([a.follow_distances for a in attempts])
    return CellSummary(
        interface=cell.interface,
        tau=cell.tau,
        speed=cell.speed,
        told_horizontal=cell.told.horizontal_lag,
        told_vertical=cell.told.vertical_response_time,
        median_follow_m=float(np.median(distances)) if distances.size else math.nan,
        p95_follow_m=float(np.percentile(distances, 95)) if distances.size else math.nan,
        landings=sum(a.outcome == "success" for a in attempts),
        attempts=len(attempts),
        crashed=sum(a.outcome == "crashed" for a in attempts),
        max_limit_excess=max(a.limit_excess for a in attempts),
    )


@dataclass
class VehicleStudyResult:
    """Every cell's summary, in the grid's order."""

    config: VehicleStudyConfig
    cells: list[CellSummary]
    wall: float

    def as_json(self) -> dict[str, dict[str, dict[str, dict[str, Any]]]]:
        """``{INTERFACE: {TAU: {SPEED: {...}}}}`` (the keys as ``%g`` numbers)."""
        out: dict[str, dict[str, dict[str, dict[str, Any]]]] = {}
        for s in self.cells:
            by_tau = out.setdefault(s.interface, {}).setdefault(f"{s.tau:g}", {})
            by_tau[f"{s.speed:g}"] = s.as_json()
        return out


def _run_cell_attempt(cells: list[Cell], position: int, index: int, settle: float) -> Any:
    return run_vehicle_attempt(cells[position], index, settle)


def run_vehicle_study(
    config: VehicleStudyConfig, **options: Unpack[StudyOptions]
) -> VehicleStudyResult:
    """Identify each cell's vehicle, then run every attempt on the study engine, stored in the
    study store (``options``: :class:`~curvitrack.studies.session.StudyOptions`; resumed)."""
    start = time.perf_counter()
    cells = build_cells(config)
    for cell in cells:
        check_study(cell.study)
    attempts = [
        Attempt(
            key=attempt_key(cell, index),
            function=_run_cell_attempt,
            args=(position, index, config.settle_time),
            seed=config.seed + index,
            method=f"{cell.interface} {cell.tau:g} s",
            speed=cell.speed,
            rung=config.rung,
            cost=cell.study.landing_time(index),
        )
        for position, cell in enumerate(cells)
        for index in range(config.attempts)
    ]
    with study_session(config.model_dump(mode="json"), **options) as session:
        payloads = session.run(
            attempts, describe, desc="vehicles", shared=cells, tally=("crashed",)
        )
    per_cell = [payloads[i : i + config.attempts] for i in range(0, len(payloads), config.attempts)]
    summaries = [summarise(cell, chunk) for cell, chunk in zip(cells, per_cell, strict=True)]
    return VehicleStudyResult(config, summaries, time.perf_counter() - start)


#: the interface whose landing rate the others are compared with, at its default gains
REFERENCE_INTERFACE, REFERENCE_TAU = "mrs", 0.2


def _fmt(value: float, digits: int = 2) -> str:
    return "-" if not math.isfinite(value) else f"{value:.{digits}f}"


def table_markdown(result: VehicleStudyResult) -> str:
    """One table per interface: a row per response time, per speed the follow distance
    (median / p95), the landings and the crashes."""
    config = result.config
    speeds = config.speeds
    lines: list[str] = []
    for interface in config.interfaces:
        header = (
            "tau [s]",
            "told [s]",
            *(f"{s:g} m/s: follow median / p95 [m], landed, crashed" for s in speeds),
            "largest command beyond the limits",
        )
        rows = []
        for tau in config.response_times:
            row = [s for s in result.cells if s.interface == interface and s.tau == tau]
            told = f"{row[0].told_horizontal:.2f} / {row[0].told_vertical:.2f}"
            cells = [
                f"{_fmt(s.median_follow_m)} / {_fmt(s.p95_follow_m)}, "
                f"{s.landings}/{s.attempts}, {s.crashed}"
                for s in row
            ]
            excess = max(s.max_limit_excess for s in row)
            rows.append((f"{tau:g}", told, *cells, f"{excess:.3g}"))
        lines += [
            f"**{interface}** (told: the step test's lags, horizontal / vertical)",
            "",
            markdown_table(header, rows),
            "",
        ]
    return "\n".join(lines)


def landing_ratios(result: VehicleStudyResult) -> list[str]:
    """The landing rate of each cell at 3 and 4 m/s against the ``mrs`` vehicle's at its default
    gains (the issue's goal: at least 90 %), where the grid has both."""
    reference = {
        s.speed: s.landings / s.attempts
        for s in result.cells
        if s.interface == REFERENCE_INTERFACE and s.tau == REFERENCE_TAU
    }
    lines = []
    for s in result.cells:
        base = reference.get(s.speed)
        if s.speed not in (3.0, 4.0) or base is None or base == 0.0:
            continue
        ratio = (s.landings / s.attempts) / base
        mark = "met" if ratio >= 0.9 else "**not met**"
        lines.append(
            f"- {s.interface}, tau {s.tau:g} s, {s.speed:g} m/s: {s.landings}/{s.attempts} "
            f"against mrs {base:.0%}: x{ratio:.2f} ({mark})"
        )
    return lines


def report_markdown(result: VehicleStudyResult) -> str:
    """The report: what ran, the tables, the landing-rate check, and the figure."""
    c = result.config
    excess = max(s.max_limit_excess for s in result.cells)
    crashes = sum(s.crashed for s in result.cells)
    lines = [
        "# The autopilot on vehicle interfaces (`curvitrack study vehicles`)",
        "",
        f"CurviTrack, the `{c.rung}` rung, the chase study's triangle, {c.attempts} attempts per "
        f"cell and speed (seeds {c.seed}..{c.seed + c.attempts - 1}), {result.wall:.0f} s of "
        "wall time. Each vehicle is set to the nominal response time tau and identified by a "
        "step test; the autopilot is told the identified lags (definitions: "
        "`curvitrack.studies.vehicle_study`).",
        "",
        table_markdown(result),
        f"Crashes in all cells: {crashes}. Largest command beyond the vehicle's limits in all "
        f"cells: {excess:.3g} m/s.",
        "",
        "Landings at 3 and 4 m/s against the `mrs` vehicle at its default gains (tau 0.2 s):",
        "",
        *(landing_ratios(result) or ["- (the grid has no mrs cell at tau 0.2 s)"]),
        "",
        "![landing rate against tau](landing_rate.png)",
        "",
    ]
    return "\n".join(lines)


def write_figure(path: str | Path, result: VehicleStudyResult) -> Path:
    """Landing rate against tau, one panel per interface, a line per speed."""
    from curvitrack.plotting import new_figure, save_figure

    c = result.config
    fig, axes = new_figure(len(c.interfaces), width=4.2, height=3.4)
    for ax, interface in zip(axes, c.interfaces, strict=True):
        for speed in c.speeds:
            row = [s for s in result.cells if s.interface == interface and s.speed == speed]
            ax.plot([s.tau for s in row], [100.0 * s.landings / s.attempts for s in row],
                    marker="o", label=f"{speed:g} m/s")  # fmt: skip
        ax.set_title(interface)
        ax.set_xlabel("nominal response time tau [s]")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("first landings succeeded [%]")
    axes[-1].legend(fontsize=8)
    return save_figure(fig, path)


def write_outputs(out_dir: str | Path, result: VehicleStudyResult) -> dict[str, Path]:
    """``vehicles.md``, ``vehicles.json`` and ``landing_rate.png`` into ``out_dir``."""
    import json

    from curvitrack.io.files import write_text

    out = Path(out_dir)
    payload = {"config": result.config.model_dump(mode="json"), "cells": result.as_json()}
    return {
        "report": write_text(out / "vehicles.md", report_markdown(result)),
        "results": write_text(out / "vehicles.json", json.dumps(payload, indent=2) + "\n"),
        "figure": write_figure(out / "landing_rate.png", result),
    }
