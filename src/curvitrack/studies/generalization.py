"""Leave-one-vessel-out study: does a predictor tuned on some hulls hold up on another one?

For every vessel of the family (:mod:`curvitrack.studies.vessel_family`) in turn, every method is
tuned by the one procedure of :mod:`curvitrack.studies.tuning` (fixed-budget coordinate search in
log space over its :data:`STUDY_METHODS` parameters, objective = sum over the tuning cases of the
1 s and 2 s mean xy errors) on the cases of **all the other vessels**, and then scored on the cases
of the vessel left out, which it has never seen. The 3D UKF gets a vessel model made from the
tuning vessels (:func:`ukf_model_for`), never the left-out one's. Every method sees the same
information, the deck pose (AprilTag) alone, as a user's pose log gives it (Table I's 4-sensor
baselines showed no gain from the other sensors: docs/prediction.md).

Work: the family's cases are simulated once; every objective evaluation is a set of (method,
parameters, case) runs, memoised in the calling process (the folds' searches share their first
steps), run as attempts on the study engine (:mod:`curvitrack.studies.engine`) and stored.

Methods (keys of the JSON output): ``curvitrack`` (self-calibrating, the default),
``curvitrack_fixed`` (the paper's fixed Ky/m, tuned), ``lkf12`` and ``ukf3d``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import Field, field_validator

from curvitrack.configbase import Config
from curvitrack.errors import InputError
from curvitrack.io.markdown import markdown_table
from curvitrack.prediction.config import UkfVesselModel
from curvitrack.studies.engine import Attempt, Engine, check_workers
from curvitrack.studies.prediction_cases import Case, CaseSettings, run_case
from curvitrack.studies.prediction_metrics import ErrorStats, error_stats, xy_errors
from curvitrack.studies.session import StudySession, study_session
from curvitrack.studies.tuning import TUNABLE, TUNING_HORIZONS, coordinate_search


@dataclass(frozen=True)
class StudyMethod:
    """A method of the study: the registry predictor, fixed config fields, tuned fields."""

    predictor: str
    fixed: dict
    tunable: tuple[str, ...]


#: study key -> method. The adaptive CurviTrack tunes its noise and its Ky/m prior.
STUDY_METHODS: dict[str, StudyMethod] = {
    "curvitrack": StudyMethod("curvitrack", {}, TUNABLE["curvitrack"]),
    "curvitrack_fixed": StudyMethod("curvitrack", {"adaptive": False}, TUNABLE["curvitrack"]),
    "lkf12": StudyMethod("lkf12", {}, TUNABLE["lkf12"]),
    "ukf3d": StudyMethod("ukf3d", {}, TUNABLE["ukf3d"]),
}


#: Where every fold's search starts: the tuned defaults of before the family existed (WAM-V
#: lawnmower and triangle, docs/prediction.md "Tuned defaults"), which never saw any vessel of the
#: family; starting from the family-tuned defaults would let each fold start from values that
#: had seen the vessel it leaves out.
FOLD_START: dict[str, dict[str, float]] = {
    "curvitrack": {
        "position_noise": 0.025,
        "velocity_noise": 0.125,
        "heading_rate_noise": 0.025,
        "lateral_drag_per_s": 0.5,
    },
    "lkf12": {"position_noise": 0.05, "velocity_noise": 0.354, "heading_rate_noise": 0.2},
    "ukf3d": {
        "position_noise": 0.2,
        "velocity_noise": 0.025,
        "yaw_rate_noise": 0.05,
        "force_noise": 50.0,
        "moment_noise": 100.0,
    },
}


class GeneralizationSettings(Config):
    """Size of the leave-one-vessel-out study."""

    vessels: tuple[str, ...] | None = Field(
        None, description="vessels of the family (None: all of FAMILY_VESSELS)"
    )
    cases_per_vessel: int = Field(
        5, ge=1, description="manoeuvre x speed cases per vessel (5: every manoeuvre)"
    )
    duration: float = Field(60.0, gt=0, description="simulated time per case [s]")
    sea_state: str = Field("vrx-task", description="wave preset of every case")
    warmup_s: float = Field(10.0, ge=0, description="predictions issued earlier are not scored [s]")
    every_s: float = Field(0.5, ge=0, description="at most one scored prediction per [s]")
    budget: int = Field(12, ge=1, description="tuning evaluations per method and fold")
    seed: int = Field(0, ge=0, description="seed of the family's cases (sensor noise, waves)")

    @field_validator("vessels")
    @classmethod
    def _enough_vessels(cls, value: tuple[str, ...] | None) -> tuple[str, ...] | None:
        if value is not None and len(set(value)) < 2:
            raise ValueError("needs at least two different vessels (one is left out)")
        return value


@dataclass
class FoldResult:
    """One left-out vessel: per horizon and method the pooled error statistics, and the tuning."""

    vessel: str
    cases: list[str]
    stats: dict[float, dict[str, ErrorStats]]
    tuned: dict[str, dict[str, float]]
    calibration: dict[str, float]


@dataclass
class GeneralizationResult:
    settings: GeneralizationSettings
    folds: list[FoldResult]

    def as_json(self) -> dict:
        """``{"vessels": {NAME: {"1": {method: {"mean", "max", "std"}}, "2": {...}}}}``."""
        return {
            "vessels": {
                fold.vessel: {
                    f"{h:g}": {
                        m: {k: getattr(s, k) for k in ("mean", "max", "std")}
                        for m, s in row.items()
                    }
                    for h, row in fold.stats.items()
                }
                for fold in self.folds
            }
        }


def ukf_model_for(vessels: Sequence[str]) -> UkfVesselModel:
    """The 3D UKF's planar model from the tuning vessels' parameters, never the left-out one's.

    Mass: the geometric mean of the vessels' masses; inertia, added masses and damping: the
    vessels' mean per unit mass (their dynamics), times that mass. The vertical (hydrostatic)
    values stay the UKF's defaults, scaled by mass (they do not enter the xy errors).
    """
    from curvitrack.sim.vessel_presets import vessel_preset

    params = [vessel_preset(name) for name in vessels]
    mass = math.exp(float(np.mean([math.log(p.mass) for p in params])))

    def per_mass(field: str) -> float:
        return mass * float(np.mean([getattr(p, field) / p.mass for p in params]))

    default = UkfVesselModel()
    scale = mass / default.mass
    vertical = {
        name: getattr(default, name) * scale
        for name in (
            "heave_stiffness",
            "heave_damping",
            "roll_inertia",
            "roll_stiffness",
            "roll_damping",
            "pitch_inertia",
            "pitch_stiffness",
            "pitch_damping",
        )
    }
    return UkfVesselModel(
        mass=mass,
        yaw_inertia=per_mass("izz"),
        added_mass_surge=per_mass("added_mass_surge"),
        added_mass_sway=per_mass("added_mass_sway"),
        added_mass_yaw=per_mass("added_mass_yaw"),
        damping_surge=per_mass("surge_linear"),
        damping_surge_quadratic=per_mass("surge_quadratic"),
        damping_sway=per_mass("sway_linear"),
        damping_sway_quadratic=per_mass("sway_quadratic"),
        damping_yaw=per_mass("yaw_linear"),
        damping_yaw_quadratic=per_mass("yaw_quadratic"),
        **vertical,
    )


# ------------------------------------------------------------------------------ evaluation
RunKey = tuple[str, str, str]  # method key, JSON of the config overrides, case name
RunResult = tuple[tuple[np.ndarray, ...], float]  # xy errors per horizon, final Ky/m (or NaN)
Shared = tuple[dict[str, Case], CaseSettings]  # the simulated cases by name, how to score them


def _run(shared: Shared, key: RunKey) -> RunResult:
    """One method with its overrides on one case: xy errors per horizon and CurviTrack's Ky/m."""
    cases, settings = shared
    method_key, overrides, case_name = key
    method = STUDY_METHODS[method_key]
    case = cases[case_name]
    try:
        run, predictor = run_case(
            method.predictor,
            case,
            TUNING_HORIZONS,
            settings,
            ("apriltag",),
            **method.fixed,
            **json.loads(overrides),
        )
    except InputError:  # the predictor diverged (a non-finite forecast): NaN errors
        return tuple(np.array([math.nan]) for _ in TUNING_HORIZONS), math.nan
    calibration = getattr(predictor, "calibration", None)
    ky = calibration.lateral_drag_per_s if calibration is not None else math.nan
    return tuple(xy_errors(run, case.truth, settings.warmup_s)), ky


def _describe(result: RunResult) -> tuple[str, dict]:
    means = [float(np.mean(e)) if len(e) else math.nan for e in result[0]]
    return "scored", {"mean_m": means, "lateral_drag_per_s": result[1]}


class _Evaluator:
    """Memoised runs (in memory and in the study store), each batch on the study engine."""

    def __init__(self, session: StudySession, shared: Shared, seed: int) -> None:
        self.session, self.shared, self.seed = session, shared, seed
        self.memo: dict[RunKey, RunResult] = {}

    def runs(self, keys: list[RunKey]) -> list[RunResult]:
        missing = list(dict.fromkeys(k for k in keys if k not in self.memo))
        if missing:
            attempts = [
                Attempt(json.dumps(k), _run, (k,), seed=self.seed, method=k[0], rung=k[2])
                for k in missing
            ]
            results = self.session.run(
                attempts, _describe, desc="generalization", shared=self.shared
            )
            self.memo.update(zip(missing, results, strict=True))
        return [self.memo[k] for k in keys]


def _keys(method_key: str, overrides: dict, cases: Sequence[str]) -> list[RunKey]:
    text = json.dumps(overrides, sort_keys=True, default=float)
    return [(method_key, text, name) for name in cases]


def _tune(
    evaluator: _Evaluator,
    method_key: str,
    tuning_cases: list[str],
    tuning_vessels: list[str],
    budget: int,
) -> tuple[dict[str, float], dict, float, float]:
    """The one coordinate search for one method on ``tuning_cases``.

    Returns the best parameters, the fixed overrides it ran with (the UKF's vessel model from
    ``tuning_vessels``), and the objective [m] of the defaults and of the best.
    """
    method = STUDY_METHODS[method_key]
    extra: dict = {}
    if method.predictor == "ukf3d":
        extra["vessel"] = ukf_model_for(tuning_vessels).model_dump()
    start = dict(FOLD_START[method.predictor])

    def cost(parameters: dict) -> float:
        total = 0.0
        for errors, _ in evaluator.runs(_keys(method_key, {**extra, **parameters}, tuning_cases)):
            if any(len(e) == 0 for e in errors):
                return math.inf
            total += sum(float(e.mean()) for e in errors)
        return total if math.isfinite(total) else math.inf  # a diverged run: never the best

    best, best_cost, _, history = coordinate_search(cost, start, budget=budget)
    return best, extra, history[0][1], best_cost


def _score(
    evaluator: _Evaluator, method_key: str, overrides: dict, test_cases: list[str]
) -> tuple[dict[float, ErrorStats], float]:
    """Pooled error statistics per horizon on ``test_cases``, and the median final Ky/m."""
    results = evaluator.runs(_keys(method_key, overrides, test_cases))
    pooled = [np.concatenate([r[0][j] for r in results]) for j in range(len(TUNING_HORIZONS))]
    stats = {h: error_stats(e) for h, e in zip(TUNING_HORIZONS, pooled, strict=True)}
    return stats, float(np.median([r[1] for r in results]))


# ------------------------------------------------------------------------------ the study
def family_vessels(settings: GeneralizationSettings) -> tuple[str, ...]:
    """The settings' vessels, checked against the family (all of it by default)."""
    from curvitrack.studies.vessel_family import FAMILY_VESSELS

    vessels = settings.vessels or FAMILY_VESSELS
    unknown = [v for v in vessels if v not in FAMILY_VESSELS]
    if unknown:
        raise InputError(f"unknown vessel(s) {unknown}; the family: {', '.join(FAMILY_VESSELS)}")
    return tuple(vessels)


def simulate_family(
    settings: GeneralizationSettings, vessels: Sequence[str], say: Callable[[str], None]
) -> tuple[dict[str, list[str]], dict[str, Case]]:
    """Each vessel's cases, simulated once: case names per vessel, and the cases by name."""
    from curvitrack.studies.vessel_family import family_cases, simulate_family_case

    by_vessel: dict[str, list[str]] = {}
    cases: dict[str, Case] = {}
    for vessel in vessels:
        chosen = family_cases(vessel, settings.seed, settings.cases_per_vessel)
        say(f"simulating {vessel}: {', '.join(c.name for c in chosen)}")
        for spec in chosen:
            cases[spec.name] = simulate_family_case(spec, settings.duration, settings.sea_state)
        by_vessel[vessel] = [c.name for c in chosen]
    return by_vessel, cases


@contextmanager
def _evaluator(
    cases: dict[str, Case],
    settings: GeneralizationSettings,
    workers: int | None,
    scheduler: str | None = None,
    out: Path | None = None,
    restart: bool = False,
    engine: Engine | None = None,
) -> Iterator[_Evaluator]:
    """A memoising evaluator over ``cases`` on the study engine, its runs stored in ``out``."""
    case_settings = CaseSettings(warmup_s=settings.warmup_s, every_s=settings.every_s)
    with study_session(
        settings.model_dump(mode="json"), engine=engine, workers=workers, scheduler=scheduler,
        out=out, restart=restart, progress=False,
    ) as session:  # fmt: skip
        yield _Evaluator(session, (cases, case_settings), settings.seed)


def tune_on_family(
    settings: GeneralizationSettings | None = None,
    methods: Sequence[str] = tuple(STUDY_METHODS),
    *,
    workers: int | None = 1,
    scheduler: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, tuple[dict[str, float], float, float]]:
    """The one tuning procedure on every vessel of the family (the defaults' tuning), its runs
    on ``workers`` local processes or the Dask cluster at ``scheduler``.

    Returns per study method its best parameters and the objective [m] of the defaults and of
    the best (sum over the cases of the 1 s and 2 s mean xy errors).
    """
    settings = settings or GeneralizationSettings()
    unknown = [m for m in methods if m not in STUDY_METHODS]
    if unknown:
        raise InputError(f"unknown method(s) {unknown}; valid: {', '.join(STUDY_METHODS)}")
    say = progress or (lambda _: None)
    vessels = family_vessels(settings)
    by_vessel, cases = simulate_family(settings, vessels, say)
    names = [name for v in vessels for name in by_vessel[v]]
    results = {}
    with _evaluator(cases, settings, workers, scheduler) as evaluator:
        for key in methods:
            say(f"tuning {key} on {len(names)} cases of {len(vessels)} vessels")
            best, _, default_cost, best_cost = _tune(
                evaluator, key, names, list(vessels), settings.budget
            )
            results[key] = (best, default_cost, best_cost)
    return results


def run_generalization_study(
    settings: GeneralizationSettings | None = None,
    *,
    workers: int | None = 1,
    scheduler: str | None = None,
    out: Path | None = None,
    restart: bool = False,
    engine: Engine | None = None,
    progress: Callable[[str], None] | None = None,
) -> GeneralizationResult:
    """Simulate the family once, then tune and score every method with each vessel left out
    (every run an attempt on the study engine, stored in ``out``'s study store: resumed)."""
    settings = settings or GeneralizationSettings()
    check_workers(workers, scheduler)
    vessels = family_vessels(settings)
    say = progress or (lambda _: None)
    by_vessel, cases = simulate_family(settings, vessels, say)
    folds = []
    with _evaluator(cases, settings, workers, scheduler, out, restart, engine) as evaluator:
        for n, vessel in enumerate(vessels, 1):
            others = [v for v in vessels if v != vessel]
            tuning_cases = [name for v in others for name in by_vessel[v]]
            stats: dict[float, dict[str, ErrorStats]] = {h: {} for h in TUNING_HORIZONS}
            tuned, calibration = {}, {}
            for key in STUDY_METHODS:
                say(f"[{n}/{len(vessels)}] {vessel} left out: tuning {key} on {others}")
                best, extra, _, _ = _tune(evaluator, key, tuning_cases, others, settings.budget)
                fold_stats, ky = _score(evaluator, key, {**extra, **best}, by_vessel[vessel])
                for h in TUNING_HORIZONS:
                    stats[h][key] = fold_stats[h]
                tuned[key] = best
                if key.startswith("curvitrack"):
                    calibration[key] = ky
            folds.append(FoldResult(vessel, by_vessel[vessel], stats, tuned, calibration))
    return GeneralizationResult(settings, folds)


# ------------------------------------------------------------------------------ outputs
def goals_markdown(result: GeneralizationResult) -> str:
    """The goals per left-out vessel, with the ratios that decide them."""
    header = (
        "left out",
        "horizon",
        "CT / LKF (goal <= 0.6)",
        "CT / fixed CT (goal <= 0.8)",
        "CT / UKF",
        "CT below UKF",
    )
    rows = []
    below_ukf = 0
    for fold in result.folds:
        for h, row in fold.stats.items():
            ct = row["curvitrack"].mean
            lkf, fixed, ukf = (row[k].mean for k in ("lkf12", "curvitrack_fixed", "ukf3d"))
            below = ct < ukf
            if h == 1.0:
                below_ukf += below
            rows.append(
                (
                    fold.vessel,
                    f"{h:g} s",
                    f"x{ct / lkf:.2f} {_mark(ct <= 0.6 * lkf)}",
                    f"x{ct / fixed:.2f} {_mark(ct <= 0.8 * fixed)}",
                    f"x{ct / ukf:.2f}",
                    "yes" if below else "no",
                )
            )
    lines = [markdown_table(header, rows), ""]
    lines.append(
        f"CurviTrack's 1 s mean is below the 3D UKF's on {below_ukf} of {len(result.folds)} "
        "left-out vessels (goal: at least half)."
    )
    return "\n".join(lines) + "\n"


def _mark(met: bool) -> str:
    return "met" if met else "**not met**"


def tables_markdown(result: GeneralizationResult) -> str:
    """One table per left-out vessel: mean / max / std per horizon and method."""
    parts = []
    for fold in result.folds:
        learnt = fold.calibration.get("curvitrack", math.nan)
        fixed = fold.calibration.get("curvitrack_fixed", math.nan)
        parts.append(
            f"### {fold.vessel} left out\n\ncases: {', '.join(fold.cases)}; Ky/m of the adaptive "
            f"CurviTrack at the end of the cases (median): {learnt:.3g} 1/s; of the fixed one "
            f"(tuned): {fixed:.3g} 1/s\n"
        )
        rows = [
            (f"{h:g} s", method, f"{s.mean:.3f}", f"{s.max:.3f}", f"{s.std:.3f}", s.count)
            for h, row in fold.stats.items()
            for method, s in row.items()
        ]
        header = ("horizon", "method", "mean [m]", "max [m]", "std [m]", "n")
        parts.append(markdown_table(header, rows))
        parts.append("")
    return "\n".join(parts)


def write_figure(path: Path, result: GeneralizationResult) -> Path:
    """Mean xy error against the left-out vessel, one panel per horizon, log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vessels = [fold.vessel for fold in result.folds]
    x = np.arange(len(vessels))
    fig, axes = plt.subplots(
        1, len(TUNING_HORIZONS), figsize=(6.5 * len(TUNING_HORIZONS), 4.2), squeeze=False
    )
    width = 0.8 / len(STUDY_METHODS)
    for ax, h in zip(axes[0], TUNING_HORIZONS, strict=True):
        for i, key in enumerate(STUDY_METHODS):
            means = [fold.stats[h][key].mean for fold in result.folds]
            stds = [fold.stats[h][key].std for fold in result.folds]
            ax.bar(x + (i - 1.5) * width, means, width, yerr=stds, capsize=2, label=key)
        ax.set_xticks(x, vessels, rotation=20)
        ax.set_yscale("log")
        ax.set_ylabel(f"mean xy error at {h:g} s [m] (bar: std)")
        ax.set_title(f"{h:g} s predictions, each vessel left out of the tuning")
        ax.grid(axis="y", alpha=0.3, which="both")
        ax.legend(fontsize=8)
    from curvitrack.plotting import save_figure

    return save_figure(fig, path, dpi=120)


def write_outputs(out_dir: Path, result: GeneralizationResult) -> dict[str, Path]:
    """report.md (goals and per-vessel tables), results.json, tuned.json, errors.png (each
    written atomically)."""
    from curvitrack.io.files import write_text

    s = result.settings
    header = (
        "# Leave-one-vessel-out study\n\n"
        f"Each vessel left out in turn; every method tuned (budget {s.budget} evaluations) on the "
        f"other vessels' cases, scored on the left-out one's. {s.cases_per_vessel} cases per "
        f"vessel of {s.duration:g} s, sea state {s.sea_state}, warm-up {s.warmup_s:g} s, scored "
        f"every {s.every_s:g} s, seed {s.seed}.\n\n## Goals\n\n"
    )
    report = write_text(
        out_dir / "report.md",
        header + goals_markdown(result) + "\n## Tables\n\n" + tables_markdown(result),
    )
    results = write_text(out_dir / "results.json", json.dumps(result.as_json(), indent=2) + "\n")
    tuned = write_text(
        out_dir / "tuned.json",
        json.dumps({f.vessel: f.tuned for f in result.folds}, indent=2, default=float) + "\n",
    )
    return {
        "report.md": report,
        "results.json": results,
        "tuned.json": tuned,
        "figure": write_figure(out_dir / "errors.png", result),
    }
