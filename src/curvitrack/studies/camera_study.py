"""``curvitrack study camera``: the AprilTag noise model checked against the real chain.

The same chases are flown with the noise model (``ChaseConfig.camera = "model"``) and with the
rendered camera and the real AprilTag detector (``"render"``: docs/simulator.md, "The rendered
camera in the loop"), on one rung of the ladder (``vrx`` by default):

1. **Range flights**: CurviTrack follows the triangle's deck at each of ``follow_heights`` (gear
   heights; the camera sits ~0.1 m above the gear, so the ranges are ~0.1 m more) for
   ``flight_duration`` without a landing, at each speed, ``flights`` seeds each: the frames at
   1.5, 3, 5 and 8 m. The UAV knows its own pose in these flights (no localisation error: the
   errors are the camera chain's alone).
2. **Chase attempts**: the chase study's attempts (its landing protocol, both predictors) at
   each speed, ``attempts`` per method: the landings, and the frames of the descent.
3. The **refit**: the noise model's parameters fitted to the rendered chain's frames of 1
   (:func:`~curvitrack.studies.camera_statistics.refit_model`); the range flights are flown a
   third time with the refitted model (``"model-refit"``) to check it.

Statistics of each mode's frames: :mod:`curvitrack.studies.camera_statistics`. Outputs
(:mod:`curvitrack.studies.camera_report`): ``camera.md``, ``camera.json``, ``refit.toml`` (the
refitted noise model as a study config: ``study chase --config OUT/refit.toml``),
``error_vs_range.png`` and ``example_frame.png``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Unpack

import numpy as np
from pydantic import Field, field_validator

from curvitrack.configbase import Config, build_config, merge_values
from curvitrack.sim.chase_config import ChaseConfig
from curvitrack.sim.closed_loop import run_chase
from curvitrack.sim.conditions import conditions
from curvitrack.studies.camera_statistics import FrameSample
from curvitrack.studies.chase_study import ChaseStudyConfig, check_study, classify
from curvitrack.studies.engine import Attempt
from curvitrack.studies.ladder import chase_values
from curvitrack.studies.session import StudyOptions, StudySession, study_session

#: the camera modes of the study; "model-refit" flies the noise model refitted to "render"
MODES = ("model", "render", "model-refit")


class CameraStudyConfig(Config):
    """The camera study's flights, attempts and statistics (module docstring)."""

    speeds: tuple[float, ...] = Field((3.0, 4.0), description="deck speeds [m/s]")
    attempts: int = Field(10, ge=1, description="chase attempts per method, speed and mode")
    methods: tuple[str, ...] = Field(
        ("curvitrack", "lkf12"), description="predictors of the chase attempts"
    )
    seed: int = Field(0, ge=0, description="base seed; attempt or flight i runs with seed + i")
    rung: str = Field("vrx", description="the ladder's rung (docs/simulator.md)")
    follow_heights: tuple[float, ...] = Field(
        (1.4, 2.9, 4.9, 7.9),
        description="gear heights above the deck of the range flights [m]: camera-deck ranges "
        "of ~1.5, 3, 5 and 8 m (the camera 0.1 m above the 0.2 m gear); docs/sensors.md gives "
        "the model's errors at 3 to 8 m",
    )
    flights: int = Field(2, ge=1, description="range flights per height, speed and mode")
    flight_duration: float = Field(30.0, gt=0.0, description="length of a range flight [s]")
    ranges: tuple[float, ...] = Field(
        (3.0, 5.0, 8.0), description="ranges where the errors are compared [m]"
    )
    range_window: float = Field(
        0.5, gt=0.0, description="frames within this distance of a range count for it [m]"
    )
    outlier_heading_deg: float = Field(
        10.0,
        gt=0.0,
        description="a heading error beyond this is an outlier [deg]: the noise model's "
        "smallest outlier (apriltag.heading_outlier_min, docs/sensors.md)",
    )
    bin_width: float = Field(0.5, gt=0.0, description="range bins of the refit [m]")
    study: ChaseStudyConfig = Field(
        default_factory=ChaseStudyConfig,
        description="the chase study whose attempts and closed loop are flown (its speed, "
        "attempts, methods and rung are set by this study)",
    )

    @field_validator("speeds", "follow_heights", "ranges")
    @classmethod
    def _positive(cls, value: tuple[float, ...]) -> tuple[float, ...]:
        if not value or any(not v > 0.0 for v in value):
            raise ValueError(f"need positive numbers, got {value}")
        return tuple(dict.fromkeys(value))

    @field_validator("methods")
    @classmethod
    def _known(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        from curvitrack.prediction.registry import check_methods

        return check_methods(value)

    @property
    def outlier_heading(self) -> float:
        """:attr:`outlier_heading_deg` in [rad]."""
        return float(np.radians(self.outlier_heading_deg))


@dataclass(frozen=True)
class Run:
    """One flight or attempt: ``kind`` "flight" (a range flight at ``height``) or "attempt"
    (the chase study's attempt ``index`` of ``method``)."""

    kind: str
    mode: str
    speed: float
    method: str
    index: int
    study: ChaseStudyConfig
    height: float = 0.0

    @property
    def key(self) -> str:
        where = f"{self.height:g}m" if self.kind == "flight" else self.method
        return f"{self.mode}/{self.kind}/{self.speed:g}ms/{where}/{self.index:05d}"


@dataclass(frozen=True)
class RunPayload:
    """What the study keeps of one run: its outcome (attempts) and its frames."""

    outcome: str
    frames: FrameSample


def _study(
    config: CameraStudyConfig, mode: str, speed: float, refit: dict[str, Any]
) -> ChaseStudyConfig:
    rung = chase_values(conditions(config.rung))
    camera = "model" if mode == "model-refit" else mode
    chase: dict[str, Any] = {"camera": camera, "speed": speed}
    if mode == "model-refit":
        chase["sensor_suite"] = {"apriltag": refit}
    values = merge_values(
        merge_values(config.study.model_dump(), rung),
        {"attempts": config.attempts, "seed": config.seed, "methods": list(config.methods),
         "chase": chase},
    )  # fmt: skip
    return build_config(ChaseStudyConfig, values, source="camera study")


def build_runs(
    config: CameraStudyConfig, modes: tuple[str, ...], refit: dict[str, Any]
) -> list[Run]:
    """The range flights of every mode of ``modes`` and the chase attempts of "model" and
    "render" among them."""
    runs = []
    for mode in modes:
        for speed in config.speeds:
            study = _study(config, mode, speed, refit)
            check_study(study)
            for height in config.follow_heights:
                runs += [Run("flight", mode, speed, "curvitrack", i, study, height)
                         for i in range(config.flights)]  # fmt: skip
            if mode != "model-refit":
                runs += [Run("attempt", mode, speed, method, i, study)
                         for method in config.methods for i in range(config.attempts)]  # fmt: skip
    return runs


def frame_sample(frames: Any) -> FrameSample:
    """The statistics' columns of a chase's :class:`~curvitrack.sim.camera_record.CameraFrames`."""
    return FrameSample(
        range=np.asarray(frames.range, dtype=float),
        position_error=np.asarray(frames.position_error(), dtype=float),
        heading_error=np.asarray(frames.heading_error(), dtype=float),
        detected=np.asarray(frames.detected, dtype=bool),
        in_view=np.asarray(frames.in_view, dtype=bool),
        tilt_deg=np.asarray(frames.tilt_deg, dtype=float),
        uav_speed=np.asarray(frames.uav_speed, dtype=float),
        flight=np.zeros(len(frames), dtype=np.int64),
    )


def fly(run: Run, duration: float) -> RunPayload:
    """One run of the study (module docstring)."""
    study = run.study
    if run.kind == "flight":
        values = study.chase_config(duration + 1.0, run.method).model_dump()
        mission = values["mission"]
        mission["follow_height"] = run.height
        mission["search_height"] = max(mission["search_height"], run.height)
        # the camera's own errors: the UAV knows its pose (the rung's localisation error would
        # add its decimetres to both modes alike)
        values.update(landing_time=None, duration=duration, localisation={})
        chase = build_config(ChaseConfig, values, source="camera study flight")
    else:
        chase = study.chase_config(study.landing_time(run.index), run.method)
    result = run_chase(chase, run.method, study.seed + run.index)
    if result.camera_frames is None:
        raise RuntimeError("the chase kept no camera record")
    outcome = classify(result) if run.kind == "attempt" else "flown"
    return RunPayload(outcome, frame_sample(result.camera_frames))


def _fly_shared(runs: list[Run], position: int, duration: float) -> RunPayload:
    return fly(runs[position], duration)


def describe(payload: RunPayload) -> tuple[str, dict[str, Any]]:
    """The store's outcome and metrics columns of one run."""
    frames = payload.frames
    return payload.outcome, {
        "frames": len(frames.range),
        "detected": int(frames.detected.sum()),
        "in_view": int(frames.in_view.sum()),
    }


@dataclass
class CameraStudyRuns:
    """Every run of the study with its payload, in the order built."""

    config: CameraStudyConfig
    runs: list[Run]
    payloads: list[RunPayload]
    refit: dict[str, Any]
    wall: float

    def frames(self, mode: str, kind: str | None = None) -> FrameSample:
        """All frames of ``mode`` (of one ``kind`` of run, or both)."""
        return FrameSample.concatenate([
            p.frames for r, p in zip(self.runs, self.payloads, strict=True)
            if r.mode == mode and (kind is None or r.kind == kind)
        ])  # fmt: skip

    def landings(self, mode: str, method: str, speed: float) -> tuple[int, int, dict[str, int]]:
        """(successes, attempts, outcome counts) of the chase attempts of one cell."""
        outcomes = [p.outcome for r, p in zip(self.runs, self.payloads, strict=True)
                    if r.kind == "attempt" and r.mode == mode and r.method == method
                    and r.speed == speed]  # fmt: skip
        counts = {o: outcomes.count(o) for o in sorted(set(outcomes))}
        return counts.get("success", 0), len(outcomes), counts


def _engine_run(
    session: StudySession, runs: list[Run], config: CameraStudyConfig
) -> list[RunPayload]:
    attempts = [
        Attempt(key=run.key, function=_fly_shared, args=(i, config.flight_duration),
                seed=run.study.seed + run.index, method=f"{run.mode} {run.method}",
                speed=run.speed, rung=config.rung,
                cost=config.flight_duration if run.kind == "flight" else 60.0)
        for i, run in enumerate(runs)
    ]  # fmt: skip
    return session.run(attempts, describe, desc="camera", shared=runs, tally=("crashed",))


def run_camera_study(config: CameraStudyConfig, **options: Unpack[StudyOptions]) -> CameraStudyRuns:
    """Fly "model" and "render", refit the model to "render", fly "model-refit" (module
    docstring); every run stored in the study store (``options``:
    :class:`~curvitrack.studies.session.StudyOptions`; resumed)."""
    from curvitrack.studies.camera_report import refit_of

    start = time.perf_counter()
    first = build_runs(config, ("model", "render"), {})
    with study_session(config.model_dump(mode="json"), **options) as session:
        payloads = _engine_run(session, first, config)
        partial = CameraStudyRuns(config, first, payloads, {}, 0.0)
        refit = refit_of(partial)
        second = build_runs(config, ("model-refit",), refit)
        payloads += _engine_run(session, second, config)
    return CameraStudyRuns(config, first + second, payloads, refit, time.perf_counter() - start)
