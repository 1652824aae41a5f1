"""The paper's prediction comparison (Table I, Fig. 3) in our simulator.

WAM-V on the figure-8 in waves; CurviTrack with AprilTag only, the 12D LKF and 3D UKF with
AprilTag, UVDAR, GNSS and IMU. Each method predicts at 1 s and 2 s from every issue time after
the warm-up; the xy errors give the table, the predicted points the figure.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Unpack

import numpy as np

from curvitrack.io.markdown import markdown_table
from curvitrack.prediction.registry import BUILT_IN
from curvitrack.studies.engine import Attempt
from curvitrack.studies.prediction_cases import Case, CaseSettings, run_case, simulate_case
from curvitrack.studies.prediction_metrics import ErrorStats, PredictionRun, error_stats, xy_errors
from curvitrack.studies.session import StudyOptions, study_session

EVALUATION_SCENARIO = "figure8"
EVALUATION_SEED = 7
#: Paper, Table I (VRX + MRS simulation): method -> horizon -> (mean, max, std) [m].
PAPER_TABLE = {
    "lkf12": {1.0: (1.71, 4.01, 1.31), 2.0: (2.56, 5.92, 1.97)},
    "ukf3d": {1.0: (0.79, 2.03, 0.51), 2.0: (1.28, 3.35, 0.89)},
    "curvitrack": {1.0: (0.48, 0.95, 0.18), 2.0: (0.90, 1.66, 0.34)},
}


@dataclass
class StudyResult:
    """Statistics per horizon and method, the runs behind them and the case."""

    stats: dict[float, dict[str, ErrorStats]]
    runs: dict[str, PredictionRun]
    case: Case
    rejections: dict[str, dict[str, int]]
    #: the baselines with AprilTag alone (CurviTrack's information): horizon -> method -> stats
    ablation: dict[float, dict[str, ErrorStats]]

    def as_json(self, with_ablation: bool = False) -> dict:
        """``{"horizons": {"1": {method: {mean, max, std}}}}`` (plus ``"apriltag_only"``)."""
        tables = {"horizons": self.stats, "apriltag_only": self.ablation}
        return {
            key: {
                f"{h:g}": {
                    m: {k: getattr(s, k) for k in ("mean", "max", "std")} for m, s in row.items()
                }
                for h, row in table.items()
            }
            for key, table in tables.items()
            if key == "horizons" or with_ablation
        }


def score_method(
    shared: tuple[Case, tuple[float, ...], CaseSettings],
    method: str,
    sensors: tuple[str, ...] | None,
    overrides: dict,
) -> tuple[PredictionRun, dict[str, int], list[ErrorStats]]:
    """One attempt of the study: ``method`` over the case (``sensors`` None: the study's
    choice), its forecasts, rejected measurements and error statistics per horizon."""
    case, horizons, settings = shared
    run, predictor = run_case(method, case, horizons, settings, sensors, **overrides)
    errors = xy_errors(run, case.truth, settings.warmup_s)
    return run, dict(predictor.rejections), [error_stats(e) for e in errors]


def _describe(payload: tuple[PredictionRun, dict, list[ErrorStats]]) -> tuple[str, dict]:
    return "scored", {"mean_m": [s.mean for s in payload[2]], "rejections": payload[1]}


def run_prediction_study(
    settings: CaseSettings | None = None,
    horizons: tuple[float, ...] = (1.0, 2.0),
    seed: int = EVALUATION_SEED,
    methods: tuple[str, ...] = BUILT_IN,
    overrides: dict[str, dict] | None = None,
    **options: Unpack[StudyOptions],
) -> StudyResult:
    """Simulate the figure-8 case (here) and score every method on it, each method (and each
    baseline's AprilTag-only ablation) one attempt on the study engine, stored in ``out``
    (``options``: :class:`~curvitrack.studies.session.StudyOptions`; here ``workers`` defaults
    to 1 and ``progress`` to False).

    ``overrides`` maps a method to config fields replacing its tuned defaults (e.g. a hull's own
    ``lateral_drag_per_s`` for CurviTrack).
    """
    settings = settings or CaseSettings()
    overrides = overrides or {}
    horizons = tuple(float(h) for h in horizons)
    case = simulate_case(EVALUATION_SCENARIO, seed, settings)
    plan = [(m, None) for m in methods] + [(m, ("apriltag",)) for m in methods if m != "curvitrack"]
    attempts = [
        Attempt(
            key=f"{method}/{'apriltag' if sensors else 'study'}",
            function=score_method,
            args=(method, sensors, overrides.get(method, {})),
            seed=seed,
            method=method,
            speed=settings.speed,
            rung=settings.sea_state,
        )
        for method, sensors in plan
    ]
    fields = {
        "settings": settings.model_dump(mode="json"), "horizons": list(horizons), "seed": seed,
        "overrides": overrides,
    }  # fmt: skip
    chosen: StudyOptions = {"workers": 1, "progress": False, **options}
    with study_session(fields, **chosen) as session:
        payloads = session.run(
            attempts, _describe, desc="prediction", shared=(case, horizons, settings)
        )
    stats: dict[float, dict[str, ErrorStats]] = {h: {} for h in horizons}
    ablation: dict[float, dict[str, ErrorStats]] = {h: {} for h in horizons}
    runs, rejections = {}, {}
    for (method, sensors), (run, rejected, errors) in zip(plan, payloads, strict=True):
        if sensors is None:
            runs[method], rejections[method] = run, rejected
        for h, s in zip(horizons, errors, strict=True):
            (ablation if sensors else stats)[h][method] = s
    return StudyResult(stats, runs, case, rejections, ablation)


def _error_cells(s: ErrorStats) -> tuple[str, str, str, int]:
    """mean, max, std [m] and the count of one method's errors, as the tables show them."""
    return f"{s.mean:.3f}", f"{s.max:.3f}", f"{s.std:.3f}", s.count


def table_markdown(result: StudyResult) -> str:
    """Table I layout, the paper's numbers alongside, CurviTrack's ratios to each baseline."""
    header = (
        "horizon",
        "method",
        "mean [m]",
        "max [m]",
        "std [m]",
        "n",
        "paper mean / max / std [m]",
    )
    rows = []
    for h, row in result.stats.items():
        for method, s in row.items():
            paper = PAPER_TABLE.get(method, {}).get(h)
            ref = " / ".join(f"{v:.2f}" for v in paper) if paper else "-"
            rows.append((f"{h:g} s", method, *_error_cells(s), ref))
    for h, row in result.ablation.items():
        for method, s in row.items():
            rows.append((f"{h:g} s", f"{method}, AprilTag only", *_error_cells(s), "-"))
    lines = [markdown_table(header, rows), ""]
    for h, row in result.stats.items():
        if "curvitrack" not in row:
            continue
        ct = row["curvitrack"]
        for base in (m for m in row if m != "curvitrack"):
            b = row[base]
            lines.append(
                f"- {h:g} s: curvitrack / {base}: mean x{ct.mean / b.mean:.2f}, "
                f"std x{ct.std / b.std:.2f}"
            )
    return "\n".join(lines) + "\n"


def write_table_csv(path: Path, result: StudyResult) -> Path:
    """``table.csv``: one row per horizon and method, the error statistics [m]."""
    from curvitrack.io.table import write_rows

    rows = [
        (f"{h:g}", method, f"{s.mean:.6f}", f"{s.max:.6f}", f"{s.std:.6f}", s.count)
        for h, row in result.stats.items()
        for method, s in row.items()
    ]
    return write_rows(path, ("horizon", "method", "mean", "max", "std", "count"), rows)


def write_figure(path: Path, result: StudyResult, settings: CaseSettings) -> Path:
    """Like the paper's Fig. 3: truth and each method's predicted points, a panel per horizon."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from curvitrack.plotting import save_figure

    horizons = list(result.stats)
    fig, axes = plt.subplots(1, len(horizons), figsize=(7 * len(horizons), 4.2), squeeze=False)
    truth = result.case.truth
    for ax, h in zip(axes[0], horizons, strict=True):
        ax.plot(truth.x, truth.y, color="black", lw=1.2, label="ground truth")
        for method, run in result.runs.items():
            j = int(np.flatnonzero(np.isclose(run.horizons, h))[0])
            keep = (run.t >= truth.t[0] + settings.warmup_s) & (run.t + h <= truth.t[-1])
            s = result.stats[h][method]
            ax.scatter(
                run.pose[keep, j, 0],
                run.pose[keep, j, 1],
                s=4,
                alpha=0.6,
                label=f"{method} (mean {s.mean:.2f} m)",
            )
        ax.set_title(f"predictions {h:g} s into the future")
        ax.set_xlabel("x east [m]")
        ax.set_ylabel("y north [m]")
        ax.set_aspect("equal")
        ax.legend(loc="best", fontsize=8)
    return save_figure(fig, path, dpi=120)


def write_outputs(out_dir: Path, result: StudyResult, settings: CaseSettings) -> dict[str, Path]:
    """table.md, table.csv, predictions.png and results.json in ``out_dir`` (each atomically)."""
    from curvitrack.io.files import write_text

    what = (
        f"{settings.vessel} on the {EVALUATION_SCENARIO}"
        if settings.real_world is None
        else f"real-world scenario {settings.real_world}"
    )
    pushed = "on" if settings.disturbances.active else "off"
    estimate = "on" if settings.localisation.active else "off"
    header = (
        f"# Prediction study: {what} at "
        f"{settings.speed:g} m/s, sea state {settings.sea_state}, disturbances {pushed}, UAV "
        f"localisation error {estimate}, {settings.duration:g} s, "
        f"warm-up {settings.warmup_s:g} s, scored every {settings.every_s:g} s\n\n"
        f"CurviTrack: {', '.join(settings.curvitrack_sensors)}; baselines: "
        f"{', '.join(settings.baseline_sensors)}. Rejected measurements: {result.rejections}\n\n"
    )
    write_text(out_dir / "table.md", header + table_markdown(result))
    write_text(
        out_dir / "results.json", json.dumps(result.as_json(with_ablation=True), indent=2) + "\n"
    )
    return {
        "table.md": out_dir / "table.md",
        "table.csv": write_table_csv(out_dir / "table.csv", result),
        "figure": write_figure(out_dir / "predictions.png", result, settings),
        "results.json": out_dir / "results.json",
    }
