"""The chase study over a range of vessel speeds: where tracking and landing break down.

The paper runs its chase at one speed. Tracking error and landing success of both predictors
depend strongly on how fast the deck turns (on the triangle the yaw rate in a turn is speed /
turn radius), so the sweep runs the same study (:func:`~curvitrack.studies.chase_study.
run_chase_study`: same seeds, same landing requests, only the speed changed) at each speed and
puts the results side by side: a table, a JSON document and a figure of median turn distance and
landing success (95 % Wilson interval) against speed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Unpack

from curvitrack.errors import InputError
from curvitrack.io.markdown import markdown_table
from curvitrack.studies.chase_study import (
    ChaseStudyConfig,
    ChaseStudyResult,
    check_study,
    outcome_counts,
    run_chase_study,
    success_rate,
    write_outputs,
)
from curvitrack.studies.engine import engine_for
from curvitrack.studies.session import StudyOptions


@dataclass(frozen=True)
class SweepPoint:
    """The chase study at one vessel speed [m/s] and the files it wrote."""

    speed: float
    result: ChaseStudyResult
    files: dict[str, Path]


def check_speeds(speeds: Sequence[float]) -> tuple[float, ...]:
    """The speeds [m/s] as a tuple; empty, non-finite, non-positive or repeated ones are errors."""
    values = tuple(float(v) for v in speeds)
    if not values:
        raise InputError("speeds: give at least one vessel speed")
    bad = [v for v in values if not (math.isfinite(v) and v > 0.0)]
    if bad:
        raise InputError(f"speeds: every speed must be a positive number [m/s], got {bad}")
    if len(set(values)) != len(values):
        raise InputError(f"speeds: a speed is repeated in {list(values)}")
    return values


def speed_folder(out_dir: str | Path, speed: float) -> Path:
    """Where the study at ``speed`` [m/s] writes its files: ``OUT/chase-{speed}ms``."""
    return Path(out_dir) / f"chase-{speed:g}ms"


def run_speed_sweep(
    config: ChaseStudyConfig,
    speeds: Sequence[float],
    out_dir: str | Path,
    *,
    announce: Callable[[float], None] | None = None,
    **options: Unpack[StudyOptions],
) -> list[SweepPoint]:
    """Run ``config`` at each speed and write each study's outputs to :func:`speed_folder`.

    Every speed is checked (vessel and UAV limits, :func:`~curvitrack.studies.chase_study.
    check_study`) before the first run. ``announce(speed)`` is called before each study. All
    speeds run on one engine (``options``: :class:`~curvitrack.studies.session.StudyOptions`;
    its ``engine``, or one for its ``workers`` / ``scheduler``); each speed has its own study
    store in its folder (resumed; ``restart`` discards them; ``out`` is not used).
    """
    values = check_speeds(speeds)
    configs = [config.with_chase(speed=v) for v in values]
    for study in configs:
        check_study(study)
    points = []
    engine = options.get("engine")
    with engine_for(engine, options.get("workers"), options.get("scheduler")) as runner:
        for speed, study in zip(values, configs, strict=True):
            if announce is not None:
                announce(speed)
            folder = speed_folder(out_dir, speed)
            here: StudyOptions = {**options, "engine": runner, "out": folder}
            result = run_chase_study(study, **here)
            points.append(SweepPoint(speed, result, write_outputs(folder, result)))
    return points


def sweep_json(points: Sequence[SweepPoint]) -> dict:
    """``{"speeds": [...], "<speed>": {method: statistics}}`` (the study's JSON per speed)."""
    return {
        "speeds": [p.speed for p in points],
        **{f"{p.speed:g}": p.result.as_json() for p in points},
    }


def sweep_table_markdown(points: Sequence[SweepPoint]) -> str:
    """One row per speed and method: turn distance, shares, landing counts with intervals."""
    header = (
        "speed [m/s]",
        "turn yaw rate [rad/s]",
        "method",
        "median turn distance [m]",
        "within 0.5 m",
        "success / aborted / crashed / missed / unfinished of N",
        "success [95% Wilson]",
    )
    rows = []
    for p in points:
        radius = p.result.config.chase.vessel_sim.geometry.triangle_radius
        for method, s in p.result.summaries.items():
            rows.append(
                (
                    f"{p.speed:g}",
                    f"{p.speed / radius:.2f}",
                    method,
                    f"{s.median_turn_distance:.2f}",
                    f"{100 * s.within_0_5:.0f} %",
                    outcome_counts(s),
                    success_rate(s),
                )
            )
    return markdown_table(header, rows)


def write_sweep_outputs(out_dir: str | Path, points: Sequence[SweepPoint]) -> dict[str, Path]:
    """Write ``speeds.md``, ``speeds.json`` and ``speeds.png`` to ``out_dir``."""
    from curvitrack.io.files import write_text
    from curvitrack.studies.chase_figures import write_speed_figure

    out = Path(out_dir)
    table = write_text(out / "speeds.md", sweep_table_markdown(points) + "\n")
    document = write_text(out / "speeds.json", json.dumps(sweep_json(points), indent=2) + "\n")
    figure = write_speed_figure(out / "speeds.png", [(p.speed, p.result) for p in points])
    return {"table": table, "results": document, "figure": figure}
