"""The paper's chasing-and-landing study (section "Chasing and Landing Results", Figs. 4 and 5).

The vessel runs the triangle with 120 deg turns; the UAV follows it with one predictor's forecasts
through the landing MPC and, at a random time, starts a landing. Every **attempt** is one seeded
closed-loop run (:func:`curvitrack.sim.closed_loop.run_chase`, seed = base seed + attempt index):

1. the UAV starts following: at the follow height above the deck with its velocity (the paper's
   protocol; ``uav_start="ahead"``: hovering ahead of the deck, it acquires the marker first);
2. a landing is requested at a time drawn uniformly from ``landing_window`` (seeded by the
   attempt's seed, the same for every method); the mission starts it once the UAV has followed for
   its ``min_follow_time``: that start is the attempt;
3. the run goes on until contact (touchdown or crash) or ``landing_budget`` seconds after the
   request; after an abort the UAV climbs, re-acquires and retries within the run.

The attempt's **outcome** (:func:`classify`) is decided by its first landing: ``crashed`` (the
gear touched the water, off the deck, at any time in the run), else ``missed`` (it touched the
deck outside the 1.0 m success radius), else ``aborted`` (the first landing was aborted: marker
unseen > 0.5 s, or a final-descent check), else ``success`` (the first landing touched down
within 1.0 m of the centre, gear within 0.15 m of the deck), else ``unfinished`` (no landing
started, or it had not ended, within the budget). ``landed_in_run`` says whether the run touched
down at all, retries included.

Tracking (Fig. 5): the horizontal UAV-deck distance at every control tick in which the mission was
in FOLLOW mode and the vessel turned faster than ``turn_rate_threshold`` (0.1 rad/s, paper),
pooled over all attempts of a method.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Literal, Self, Unpack

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, field_validator, model_validator

from curvitrack.configbase import Config, build_config, merge_values
from curvitrack.control.mission_types import AttemptOutcome
from curvitrack.errors import InputError
from curvitrack.io.markdown import markdown_table
from curvitrack.prediction.measurements import SENSOR_NAMES
from curvitrack.sim.chase_config import ChaseConfig, check_chase
from curvitrack.sim.chase_log import ChaseResult
from curvitrack.sim.closed_loop import run_chase
from curvitrack.sim.sensors import sensor_rng
from curvitrack.studies.engine import Attempt
from curvitrack.studies.session import StudyOptions, study_session
from curvitrack.studies.statistics import share_within, wilson_interval

#: the paper's numbers (VRX + MRS simulation, "Chasing and Landing Results").
PAPER: dict[str, dict[str, float]] = {
    "curvitrack": {"median_turn_distance_m": 0.67, "within_1_0": 0.80, "success": 25},
    "lkf12": {"median_turn_distance_m": 0.97, "success": 18},
}
PAPER_ATTEMPTS = 50  # the paper's attempts per method
OUTCOMES = ("success", "aborted", "crashed", "missed", "unfinished")
#: the outcomes that put the UAV in the water or off the deck: what a campaign report lists
OFF_DECK = ("crashed", "missed")
METHODS = ("curvitrack", "lkf12")
#: the closed loop's fields that a study TOML gives in its ``chase`` table, not at the top
CHASE_FIELDS = ("scenario", "vessel", "speed", "sea_state", "uav_start")


class ChaseStudyConfig(Config):
    """What the chase study simulates; every number with its unit and source.

    The closed loop of every attempt is ``chase`` (a :class:`ChaseConfig`): the study adds the
    attempts, their landing requests and what each method fuses.
    """

    attempts: int = Field(50, ge=1, description="landing attempts per method (paper: 50)")
    seed: int = Field(0, ge=0, description="base seed; attempt i runs with seed + i")
    methods: tuple[str, ...] = Field(METHODS, description="predictors compared (paper: 2)")
    landing_window: tuple[float, float] = Field(
        (10.0, 52.0),
        description="the landing request time is drawn uniformly from [start, end] [s]; the "
        "default spans one lap of the triangle at 3 m/s (125.7 m, 42 s) after a 10 s "
        "settling time, so requests fall on straights and turns alike",
    )
    landing_budget: float = Field(
        30.0,
        gt=0.0,
        description="the run ends this long after the request unless a contact ends it [s] "
        "(room for one abort, climb, re-acquisition and retry)",
    )
    baseline_sensors: Literal["apriltag", "four"] = Field(
        "apriltag",
        description="what the baselines fuse: the same AprilTag poses as CurviTrack (default, "
        "the same measurements for every method), or AprilTag, UVDAR, GNSS and IMU (the paper's "
        "baseline setup); CurviTrack always gets AprilTag alone",
    )
    turn_rate_threshold: float = Field(
        0.1, gt=0.0, description="a tick is 'in a turn' above this |yaw rate| [rad/s] (paper)"
    )
    #: the study's defaults of its chase's fields, laid under a given ``chase`` table
    chase_defaults: ClassVar[dict[str, Any]] = {"uav_start": "following"}

    chase: ChaseConfig = Field(
        default_factory=ChaseConfig,
        description="the template of every attempt's closed loop: its scenario (the triangle "
        "with 120 deg turns), vessel (a WAM-V hull with thrusters able to hold the chase "
        "speed; VRX's WAM-V holds 1.37 m/s), speed (3 m/s, the paper's fastest water run), sea "
        "state and UAV start are the chase's; the default UAV start is 'following', the "
        "paper's protocol ('once the UAV was following the USV, the mission controller "
        "initiated landing at a random time'). The study sets each attempt's sensors, landing "
        "time and duration",
    )

    @model_validator(mode="before")
    @classmethod
    def _chase_table(cls, values: Any) -> Any:
        if not isinstance(values, dict):
            return values
        moved = [name for name in CHASE_FIELDS if name in values]
        if moved:
            raise ValueError(
                f"{', '.join(moved)}: a setting of the closed loop; give it in the study's "
                f"chase table ([chase] in a study TOML), e.g. chase.{moved[0]}"
            )
        chase = values.get("chase", {})
        if isinstance(chase, dict):
            values = {**values, "chase": merge_values(cls.chase_defaults, chase)}
        return values

    @field_validator("methods")
    @classmethod
    def _known(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        from curvitrack.prediction.registry import check_methods

        return check_methods(value)

    @model_validator(mode="after")
    def _window(self) -> ChaseStudyConfig:
        start, end = self.landing_window
        if not (math.isfinite(start) and math.isfinite(end) and 0.0 <= start <= end):
            raise ValueError(f"landing_window: need 0 <= start <= end, got {self.landing_window}")
        return self

    def sensors(self, method: str) -> tuple[str, ...]:
        """The sensors ``method`` fuses in this study."""
        if method == "curvitrack" or self.baseline_sensors == "apriltag":
            return ("apriltag",)
        return SENSOR_NAMES

    def chase_config(self, landing_time: float, method: str = "curvitrack") -> ChaseConfig:
        """The closed-loop config of one attempt of ``method`` with its landing request [s]."""
        values = self.chase.model_dump()
        values.update(
            sensors=self.sensors(method),
            landing_time=landing_time,
            duration=landing_time + self.landing_budget,
        )
        return build_config(ChaseConfig, values, source="chase study")

    def with_chase(self, **values: Any) -> Self:
        """This study with the closed loop's fields ``values`` changed (validated), e.g.
        ``with_chase(speed=4.0)``."""
        merged = merge_values(self.model_dump(), {"chase": values})
        return build_config(type(self), merged, source="chase study")

    def landing_time(self, index: int) -> float:
        """The landing request time [s] of attempt ``index`` (seeded, equal for all methods)."""
        start, end = self.landing_window
        return float(sensor_rng(self.seed + index, "landing_request").uniform(start, end))


@dataclass(frozen=True)
class AttemptRecord:
    """What the study keeps of one attempt (one closed-loop run).

    Attributes:
        method, index, seed: the predictor, the attempt's index and its run seed.
        landing_time: the landing request [s]; started: when the first landing began [s] or None.
        outcome: one of :data:`OUTCOMES` (module docstring); reason: the mission's reason for
            the first landing's end (e.g. why it aborted), "" if it did not end.
        time_to_land: first landing's start to touchdown [s] for a success, else None.
        landed_in_run: the run touched down successfully, retries included.
        retries: landings after the first one; contact_offset: touchdown offset [m] or None.
        turn_distances: horizontal UAV-deck distances [m] of the FOLLOW ticks in turns.
        follow_ticks: FOLLOW ticks of the run; failures: predictor/MPC failures logged.
        simulated, wall: simulated and wall-clock time of the run [s].
        touchdown_speed: at a touchdown on the deck (success or not), the UAV's downward speed
            relative to the deck's heave rate [m/s] (positive: closing); None without one.
    """

    method: str
    index: int
    seed: int
    landing_time: float
    started: float | None
    outcome: str
    reason: str
    time_to_land: float | None
    landed_in_run: bool
    retries: int
    contact_offset: float | None
    turn_distances: NDArray[np.float64]
    follow_ticks: int
    failures: int
    simulated: float
    wall: float
    touchdown_speed: float | None = None


def classify(result: ChaseResult) -> str:
    """The attempt's outcome from one run (module docstring)."""
    contact = result.contact
    if contact is not None and contact.kind == "crash":
        return "crashed"
    if contact is not None and not contact.success:
        return "missed"
    if not result.attempts:
        return "unfinished"
    first = result.attempts[0]
    if first.outcome == AttemptOutcome.ABORT:
        return "aborted"
    if contact is not None and contact.success and len(result.attempts) == 1:
        return "success"
    return "unfinished"


def turn_distances(result: ChaseResult, threshold: float) -> NDArray[np.float64]:
    """Horizontal UAV-deck distances [m] at FOLLOW ticks with |vessel yaw rate| > threshold."""
    follow = np.fromiter((m == "follow" for m in result.mode), bool, len(result.mode))
    turning = np.abs(result.vessel_heading_rate) > threshold
    return result.distance[follow & turning]


def record(result: ChaseResult, index: int, landing_time: float, threshold: float) -> AttemptRecord:
    """Reduce one run to its :class:`AttemptRecord`."""
    outcome = classify(result)
    started = result.attempts[0].start if result.attempts else None
    contact = result.contact
    # a success has a contact and exactly one attempt (classify)
    time_to_land = (
        contact.t - started
        if outcome == "success" and contact is not None and started is not None
        else None
    )
    return AttemptRecord(
        method=result.predictor,
        index=index,
        seed=result.seed,
        landing_time=landing_time,
        started=started,
        outcome=outcome,
        reason=result.attempts[0].reason if result.attempts else "",
        time_to_land=time_to_land,
        landed_in_run=result.success,
        retries=max(0, len(result.attempts) - 1),
        contact_offset=None if contact is None else contact.offset,
        turn_distances=turn_distances(result, threshold),
        follow_ticks=sum(m == "follow" for m in result.mode),
        failures=len(result.failures),
        simulated=float(result.t[-1]) if len(result.t) else 0.0,
        wall=result.wall_time,
        touchdown_speed=(
            -contact.vertical_speed if contact is not None and contact.kind == "touchdown" else None
        ),
    )


def run_attempt(
    config: ChaseStudyConfig, method: str, index: int, keep_run: bool = False
) -> tuple[AttemptRecord, ChaseResult | None]:
    """Run attempt ``index`` with predictor ``method``; the full run too when ``keep_run``."""
    landing_time = config.landing_time(index)
    result = run_chase(config.chase_config(landing_time, method), method, config.seed + index)
    summary = record(result, index, landing_time, config.turn_rate_threshold)
    return summary, (result if keep_run else None)


@dataclass(frozen=True)
class MethodSummary:
    """The table row of one method (definitions: module docstring, docs/studies.md)."""

    method: str
    attempts: int
    counts: dict[str, int]
    success_interval: tuple[float, float]
    median_turn_distance: float
    within_0_5: float
    within_1_0: float
    turn_samples: int
    mean_time_to_land: float
    landed_in_run: int
    failures: int
    touchdowns: int = 0
    touchdown_speed_median: float = math.nan
    touchdown_speed_p95: float = math.nan

    def as_json(self) -> dict:
        return {
            "median_turn_distance_m": self.median_turn_distance,
            "within_0_5": self.within_0_5,
            "within_1_0": self.within_1_0,
            "turn_samples": self.turn_samples,
            "landings": {"attempts": self.attempts, **self.counts},
            "success_wilson_95": list(self.success_interval),
            "mean_time_to_land_s": self.mean_time_to_land,
            "landed_in_run": self.landed_in_run,
            "failures": self.failures,
            "touchdowns": self.touchdowns,
            "touchdown_speed_median_m_s": self.touchdown_speed_median,
            "touchdown_speed_p95_m_s": self.touchdown_speed_p95,
        }


def summarise(method: str, records: Sequence[AttemptRecord]) -> MethodSummary:
    """Pool one method's attempts into its table row (NaN where there is no sample)."""
    if not records:
        raise InputError(f"no attempts of method {method!r} to summarise")
    counts = {name: sum(r.outcome == name for r in records) for name in OUTCOMES}
    distances = np.concatenate([r.turn_distances for r in records])
    times = [r.time_to_land for r in records if r.time_to_land is not None]
    speeds = np.array([r.touchdown_speed for r in records if r.touchdown_speed is not None])
    return MethodSummary(
        method=method,
        attempts=len(records),
        counts=counts,
        success_interval=wilson_interval(counts["success"], len(records)),
        median_turn_distance=float(np.median(distances)) if distances.size else math.nan,
        within_0_5=share_within(distances, 0.5),
        within_1_0=share_within(distances, 1.0),
        turn_samples=int(distances.size),
        mean_time_to_land=float(np.mean(times)) if times else math.nan,
        landed_in_run=sum(r.landed_in_run for r in records),
        failures=sum(r.failures for r in records),
        touchdowns=len(speeds),
        touchdown_speed_median=float(np.median(speeds)) if speeds.size else math.nan,
        touchdown_speed_p95=float(np.percentile(speeds, 95)) if speeds.size else math.nan,
    )


@dataclass
class ChaseStudyResult:
    """All attempts, the rows of the table and one full example run per method."""

    config: ChaseStudyConfig
    records: dict[str, list[AttemptRecord]]
    summaries: dict[str, MethodSummary]
    examples: dict[str, ChaseResult]
    wall: float

    def as_json(self) -> dict:
        return {method: s.as_json() for method, s in self.summaries.items()}


def check_study(config: ChaseStudyConfig) -> None:
    """Raise :class:`InputError` before any run if a method's closed loop is not feasible
    (:func:`~curvitrack.sim.chase_config.check_chase`: vessel, UAV and mission limits)."""
    for method in config.methods:
        check_chase(config.chase_config(config.landing_window[1], method))


#: the fields that only set which attempts a study runs (the store's ``extent``): attempt i of
#: a method is the same whatever the number of attempts and whichever other methods run, so a
#: study is extended on the same --out with more attempts or another method (a plugin's too)
STUDY_EXTENT = ("attempts", "methods")


def attempt_key(speed: float, index: int, method: str) -> str:
    """The store's key of attempt ``index`` of ``method`` at vessel speed ``speed`` [m/s]."""
    return f"{speed:g}ms/{index:07d}/{method}"


def replay_command(folder: str | Path, key: str) -> str:
    """The command line that flies the stored attempt ``key`` of the study in ``folder`` again
    with its whole log (:mod:`curvitrack.studies.replay`)."""
    return f"curvitrack study replay --out {folder} --key {key}"


def attempts_of(config: ChaseStudyConfig, example_index: int = 0) -> list[Attempt]:
    """The study's attempts, index-major (attempt ``example_index`` keeps its whole run); each
    runs :func:`run_attempt` with ``config`` as the engine's shared data."""
    return [
        Attempt(
            key=attempt_key(config.chase.speed, index, method),
            function=run_attempt,
            args=(method, index, index == example_index),
            seed=config.seed + index,
            method=method,
            speed=config.chase.speed,
            rung=config.chase.sea_state,
            cost=config.landing_time(index),  # the following before the request dominates
        )
        for index in range(config.attempts)
        for method in config.methods
    ]


def describe(payload: tuple[AttemptRecord, ChaseResult | None]) -> tuple[str, dict]:
    """The store's outcome and metrics columns of one attempt."""
    record = payload[0]
    metrics = {k: v for k, v in record.__dict__.items() if k != "turn_distances"}
    metrics["turn_samples"] = len(record.turn_distances)
    return record.outcome, metrics


def run_chase_study(
    config: ChaseStudyConfig, *, example_index: int = 0, **options: Unpack[StudyOptions]
) -> ChaseStudyResult:
    """Run every attempt of every method on the study engine, storing them in the study store
    (``options``: :class:`~curvitrack.studies.session.StudyOptions`; a store that holds attempts
    of this configuration is resumed).

    The configs are checked (:func:`check_chase`) before any attempt runs; attempt
    ``example_index`` of each method is kept whole for the example figure. The table is built
    from the store in attempt order: the same for any worker count, order or resume.
    """
    if not 0 <= example_index < config.attempts:
        raise InputError(f"example_index must be in [0, {config.attempts}), got {example_index}")
    check_study(config)
    start = time.perf_counter()
    attempts = attempts_of(config, example_index)
    with study_session(config.model_dump(mode="json"), extent=STUDY_EXTENT, **options) as session:
        payloads = session.run(
            attempts, describe, desc=f"chase {config.chase.speed:g} m/s", shared=config,
            tally=OFF_DECK,
        )  # fmt: skip
    records: dict[str, list[AttemptRecord]] = {m: [] for m in config.methods}
    examples: dict[str, ChaseResult] = {}
    for summary, run in payloads:
        records[summary.method].append(summary)
        if run is not None:
            examples[summary.method] = run
    summaries = {m: summarise(m, records[m]) for m in config.methods}
    return ChaseStudyResult(config, records, summaries, examples, time.perf_counter() - start)


def _fmt(value: float | None, digits: int = 2) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def outcome_counts(s: MethodSummary) -> str:
    """``success / aborted / crashed / missed / unfinished of N`` of one method."""
    c = s.counts
    return (
        f"{c['success']} / {c['aborted']} / {c['crashed']} / {c['missed']} / "
        f"{c['unfinished']} of {s.attempts}"
    )


def success_rate(s: MethodSummary) -> str:
    """The success share with its 95 % Wilson interval, in percent."""
    low, high = s.success_interval
    return f"{100 * s.counts['success'] / s.attempts:.0f} % [{100 * low:.0f}, {100 * high:.0f}]"


def table_markdown(result: ChaseStudyResult) -> str:
    """The study's table with the paper's numbers beside ours."""
    header = (
        "method",
        "median turn distance [m] (paper)",
        "within 0.5 m",
        "within 1.0 m (paper)",
        "success / aborted / crashed / missed / unfinished of N",
        "success [95% Wilson] (paper)",
        "mean time to land [s]",
        "landed in run (retries incl.)",
        "touchdown speed rel. deck, median / p95 [m/s]",
    )
    rows = []
    for method, s in result.summaries.items():
        paper = PAPER.get(method, {})
        paper_d = paper.get("median_turn_distance_m")
        paper_w = paper.get("within_1_0")
        paper_s = paper.get("success")
        paper_rate = f"{paper_s}/{PAPER_ATTEMPTS}" if paper_s else "-"
        rows.append(
            (
                method,
                f"{_fmt(s.median_turn_distance)} ({_fmt(paper_d)})",
                f"{_fmt(100 * s.within_0_5, 0)} %",
                f"{_fmt(100 * s.within_1_0, 0)} % ({'~80 %' if paper_w else '-'})",
                outcome_counts(s),
                f"{success_rate(s)} ({paper_rate})",
                _fmt(s.mean_time_to_land, 1),
                f"{s.landed_in_run} of {s.attempts}",
                f"{_fmt(s.touchdown_speed_median)} / {_fmt(s.touchdown_speed_p95)}",
            )
        )
    return markdown_table(header, rows)


def write_outputs(out_dir: str | Path, result: ChaseStudyResult) -> dict[str, Path]:
    """Write ``table.md``, ``attempts.csv``, ``results.json`` and the two figures to ``out_dir``."""
    import json
    from pathlib import Path

    from curvitrack.io.files import write_text
    from curvitrack.studies.chase_figures import write_example_figure, write_histogram

    out = Path(out_dir)
    written: dict[str, Path] = {}
    written["table"] = write_text(out / "table.md", table_markdown(result) + "\n")
    written["attempts"] = write_attempts_csv(out / "attempts.csv", result)
    payload = {"config": result.config.model_dump(mode="json"), **result.as_json()}
    written["results"] = write_text(out / "results.json", json.dumps(payload, indent=2) + "\n")
    written["histogram"] = write_histogram(out / "turn_distance_histogram.png", result)
    written["example"] = write_example_figure(out / "example_run.png", result)
    return written


def write_attempts_csv(path: Path, result: ChaseStudyResult) -> Path:
    """``attempts.csv``: one row per attempt, its record's fields (the turn distances as their
    count, ``turn_samples``; an empty cell where a field is None)."""
    from curvitrack.io.table import write_rows

    columns = (
        "method", "index", "seed", "landing_time", "started", "outcome", "reason", "time_to_land",
        "landed_in_run", "retries", "contact_offset", "turn_samples", "failures", "simulated",
        "touchdown_speed",
    )  # fmt: skip
    rows = []
    for records in result.records.values():
        for r in records:
            values = {**r.__dict__, "turn_samples": len(r.turn_distances)}
            rows.append([values[c] for c in columns])
    return write_rows(path, columns, rows)
