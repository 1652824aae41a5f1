"""The reproduction report: one Markdown file with the prediction and chase studies' tables and
figures, our numbers beside the paper's, and the project's goals checked on the numbers."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from curvitrack.io.files import write_text
from curvitrack.io.markdown import markdown_table
from curvitrack.studies.chase_study import ChaseStudyResult
from curvitrack.studies.chase_study import table_markdown as chase_table
from curvitrack.studies.chase_sweep import SweepPoint, sweep_table_markdown
from curvitrack.studies.generalization import GeneralizationResult, goals_markdown
from curvitrack.studies.vehicle_study import VehicleStudyResult
from curvitrack.studies.vehicle_study import table_markdown as table_markdown_vehicles


@dataclass(frozen=True)
class Goal:
    """One goal of the project, the measured value and whether it is met."""

    name: str
    measured: str
    met: bool


def chase_goals(result: ChaseStudyResult) -> list[Goal]:
    """The project's goals for the chase study (the paper's direction and size, and beyond it).

    Needs both ``curvitrack`` and ``lkf12`` in the study; an empty list otherwise.
    """
    s = result.summaries
    if not {"curvitrack", "lkf12"} <= set(s):
        return []
    ct, lkf = s["curvitrack"], s["lkf12"]
    ratio = ct.median_turn_distance / lkf.median_turn_distance
    ct_rate = ct.counts["success"] / ct.attempts
    lkf_rate = lkf.counts["success"] / lkf.attempts
    crashes = sum(x.counts["crashed"] for x in s.values())
    missed = sum(x.counts["missed"] for x in s.values())
    return [
        Goal(
            "CurviTrack median turn distance <= 0.7 x the 12D LKF's",
            f"{ct.median_turn_distance:.2f} / {lkf.median_turn_distance:.2f} m = x{ratio:.2f}",
            math.isfinite(ratio) and ratio <= 0.7,
        ),
        Goal(
            "CurviTrack landing success >= 10 points above the 12D LKF's",
            f"{100 * ct_rate:.0f} % vs {100 * lkf_rate:.0f} % "
            f"({100 * (ct_rate - lkf_rate):+.0f} points)",
            ct_rate - lkf_rate >= 0.10 - 1e-12,
        ),
        Goal("zero crashes", f"{crashes} crashes in all attempts", crashes == 0),
        Goal(
            "no touchdown outside the success radius",
            f"{missed} touchdowns beyond 1.0 m (on the deck)",
            missed == 0,
        ),
        Goal(
            "CurviTrack median turn distance <= 0.5 m",
            f"{ct.median_turn_distance:.2f} m",
            ct.median_turn_distance <= 0.5,
        ),
        Goal("CurviTrack >= 80 % successful landings", f"{100 * ct_rate:.0f} %", ct_rate >= 0.8),
    ]


def goals_table(goals: Sequence[Goal]) -> str:
    """The goals as a Markdown table: each goal, what was measured, whether it is met."""
    return markdown_table(
        ("goal", "measured", "met"), ((g.name, g.measured, "yes" if g.met else "NO") for g in goals)
    )


def _link(path: Path, base: Path) -> str:
    return Path(os.path.relpath(path, base)).as_posix()


def chase_section(chase: ChaseStudyResult, files: dict[str, Path], out_dir: Path) -> list[str]:
    """The Markdown lines of one chase study (one vessel speed)."""
    c = chase.config
    sensors = (
        "the same AprilTag poses"
        if c.baseline_sensors == "apriltag"
        else "AprilTag, UVDAR, GNSS and IMU for the 12D LKF, AprilTag for CurviTrack"
    )
    loop = c.chase
    radius = loop.vessel_sim.geometry.triangle_radius
    lines = [
        f"### `{loop.vessel}` at {loop.speed:g} m/s",
        "",
        f"Triangle with 120 deg turns (radius {radius:g} m, yaw rate "
        f"{loop.speed / radius:.2f} rad/s in turns), "
        f"sea state `{loop.sea_state}`; {c.attempts} attempts per method (seeds "
        f"{c.seed}..{c.seed + c.attempts - 1}), each a closed-loop run with the landing requested "
        f"at a random time in [{c.landing_window[0]:g}, {c.landing_window[1]:g}] s; both "
        f"predictors on {sensors}. Wall time {chase.wall:.0f} s.",
        "",
        chase_table(chase),
        "",
        f"![turn distances, {loop.speed:g} m/s]({_link(files['histogram'], out_dir)})",
        "",
        f"![example run, {loop.speed:g} m/s]({_link(files['example'], out_dir)})",
        "",
    ]
    goals = chase_goals(chase)
    if goals:
        lines += ["Goals:", "", goals_table(goals), ""]
    lines += [
        f"Per-attempt rows: [{files['attempts'].name}]({_link(files['attempts'], out_dir)}); "
        f"statistics as JSON: [{files['results'].name}]({_link(files['results'], out_dir)}).",
        "",
    ]
    return lines


def write_report(
    out_dir: Path,
    *,
    prediction_table: str,
    prediction_header: str,
    prediction_figure: Path,
    generalization: tuple[GeneralizationResult, dict[str, Path]] | None = None,
    chases: Sequence[SweepPoint],
    sweep_figure: Path | None = None,
    ladder: LadderSection | None = None,
    vrx_chases: tuple[Sequence[SweepPoint], Path | None] | None = None,
    real_world: RealWorldSection | None = None,
    vehicles: tuple[VehicleStudyResult, dict[str, Path]] | None = None,
    command: str,
    timings: dict[str, float],
) -> Path:
    """Write ``out_dir/report.md`` and return its path.

    Args:
        prediction_table: the prediction study's Markdown table (paper's Table I beside ours).
        prediction_header: one paragraph on what the prediction study simulated.
        prediction_figure: its PNG; generalization: the leave-one-vessel-out study and its
            files; chases: the chase study at each vessel speed with its
            written files (linked relative to ``out_dir``).
        sweep_figure: the figure of all chase studies against speed (``chase_sweep``), if any.
        ladder: the prediction study on every rung (Table I per rung and the figure of the 1 s
            error against the rung); vrx_chases: the chase against speed on ``vrx`` and its
            figure; real_world: the real-world presets' prediction and chase studies;
            vehicles: the vehicle-interface study and its files.
        command: the command line that produced the report.
        timings: wall time per part [s].
    """
    out_dir = Path(out_dir)
    lines = [
        "# CurviTrack: reproduction report",
        "",
        f"Produced by `{command}`. Wall time: "
        + ", ".join(f"{name} {seconds:.0f} s" for name, seconds in timings.items())
        + ". Our simulator is not Gazebo + MRS: the method is the paper's, the numbers are ours.",
        "",
        "## Trajectory prediction (paper Table I, Fig. 3)",
        "",
        prediction_header.strip().lstrip("#").strip(),
        "",
        prediction_table.strip(),
        "",
        f"![predictions]({_link(prediction_figure, out_dir)})",
        "",
        *_ladder_section(ladder, out_dir),
        *_generalization_section(generalization, out_dir),
        "## Chasing and landing (paper Figs. 4, 5 and the landing counts)",
        "",
        "Paper (VRX + MRS): median turn distance 0.67 m (CurviTrack) vs 0.97 m (12D LKF), ~80 % "
        "within 1.0 m, twice as many within 0.5 m; landings 25/50 vs 18/50.",
        "",
        "An attempt's outcome is its first landing (docs/studies.md): success = touchdown within "
        "1.0 m of the deck centre with the gear within 0.15 m of the deck; aborted = marker "
        "unseen > 0.5 s or a final-descent check; crashed = the gear on the water; missed = on "
        "the deck beyond 1.0 m; unfinished = no landing started or ended within the budget. Turn "
        "distance: horizontal UAV-deck distance while following with |yaw rate| > 0.1 rad/s, "
        "pooled over the attempts.",
        "",
    ]
    if sweep_figure is not None:
        lines += [
            "All speeds side by side (same seeds and landing requests, only the speed changed):",
            "",
            sweep_table_markdown(chases),
            "",
            f"![chase against speed]({_link(sweep_figure, out_dir)})",
            "",
        ]
    for point in chases:
        lines += chase_section(point.result, point.files, out_dir)
    lines += _vrx_section(vrx_chases, out_dir)
    lines += _real_world_section(real_world, out_dir)
    lines += _vehicles_section(vehicles, out_dir)
    return write_text(out_dir / "report.md", "\n".join(lines))


def _vehicles_section(
    vehicles: tuple[VehicleStudyResult, dict[str, Path]] | None, out_dir: Path
) -> list[str]:
    if vehicles is None:
        return []
    result, files = vehicles
    return [
        "## The autopilot on vehicle interfaces (`curvitrack study vehicles`)",
        "",
        "Beyond the paper: each simulated vehicle interface (MRS-like tracker, a first-order "
        "velocity lag, PX4's velocity controller) set to a nominal response time tau and "
        "identified by a step test; the autopilot, told the identified lags, chases and lands "
        '(CurviTrack, the `vrx` rung; docs/mission.md, "Vehicle interfaces").',
        "",
        table_markdown_vehicles(result),
        f"![landing rate against tau]({_link(files['figure'], out_dir)})",
        "",
        f"Report: [{files['report'].name}]({_link(files['report'], out_dir)}), cells as JSON: "
        f"[{files['results'].name}]({_link(files['results'], out_dir)}).",
        "",
    ]


@dataclass(frozen=True)
class LadderSection:
    """The prediction study on every rung: Table I per rung (Markdown) and the figure."""

    table: str
    figure: Path


@dataclass(frozen=True)
class RealWorldSection:
    """The real-world presets: prediction tables (title, Markdown) and chase studies."""

    predictions: Sequence[tuple[str, str]]
    chases: Sequence[tuple[str, ChaseStudyResult, dict[str, Path]]]


def _ladder_section(ladder: LadderSection | None, out_dir: Path) -> list[str]:
    if ladder is None:
        return []
    return [
        "### On the ladder of conditions",
        "",
        "The same case on each rung (docs/simulator.md, fixed before any run): `ideal` (waves "
        "only), `vrx` (VRX's example world: wind 5 m/s with gusts, current 0.2 m/s, wave forces, "
        "the UAV's localisation error) and `rough`. Nothing was tuned on them.",
        "",
        ladder.table.strip(),
        "",
        f"![error against the rung]({_link(ladder.figure, out_dir)})",
        "",
    ]


def _vrx_section(vrx: tuple[Sequence[SweepPoint], Path | None] | None, out_dir: Path) -> list[str]:
    if vrx is None:
        return []
    points, figure = vrx
    lines = [
        "## Chasing and landing on `vrx` (wind, current, wave forces, UAV localisation error)",
        "",
        "The same study, seeds and landing requests on the `vrx` rung.",
        "",
        sweep_table_markdown(points),
        "",
    ]
    if figure is not None:
        lines += [f"![chase against speed on vrx]({_link(figure, out_dir)})", ""]
    for point in points:
        goals = chase_goals(point.result)
        lines += [f"Goals at {point.speed:g} m/s:", "", goals_table(goals), ""]
    return lines


def _real_world_section(real_world: RealWorldSection | None, out_dir: Path) -> list[str]:
    if real_world is None:
        return []
    lines = [
        "## The paper's real-world scenarios (presets, docs/simulator.md)",
        "",
        "A board dragged by a running person (`land-board`), an inflatable towed behind a "
        "paddle-driven boat (`towed-dinghy`) and a 4.5 m USV (`usv-5m`), ideal conditions.",
        "",
    ]
    for title, table in real_world.predictions:
        lines += [f"### Prediction: {title}", "", table.strip(), ""]
    for title, result, files in real_world.chases:
        lines += [f"### Chase: {title}", "", chase_table(result), ""]
        lines += [f"![turn distances, {title}]({_link(files['histogram'], out_dir)})", ""]
    return lines


def _generalization_section(
    generalization: tuple[GeneralizationResult, dict[str, Path]] | None, out_dir: Path
) -> list[str]:
    """The leave-one-vessel-out study: goals per left-out vessel, figure, link to the tables."""
    if generalization is None:
        return []
    result, files = generalization
    s = result.settings
    return [
        "## Boats it was not tuned on (leave one vessel out)",
        "",
        f"Each vessel of the family left out in turn; every method tuned (budget {s.budget}) on "
        f"the others, scored on it; {s.cases_per_vessel} cases of {s.duration:g} s per vessel, "
        "all methods on the deck pose alone. Per-vessel tables: "
        f"[{_link(files['report.md'], out_dir)}]({_link(files['report.md'], out_dir)}). "
        "Short runs and a small budget favour the methods that learn nothing while they run "
        "(CurviTrack's calibration needs turns, and a 40 s case scores 30 s); the study's own "
        "size, `curvitrack study generalization --out DIR` (5 cases of 60 s, budget 8), and its "
        "measured result are in docs/prediction.md.",
        "",
        goals_markdown(result).strip(),
        "",
        f"![error against vessel]({_link(files['figure'], out_dir)})",
        "",
    ]
