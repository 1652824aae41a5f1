"""What ``curvitrack reproduce`` runs, fixed before it was measured, and the runs themselves.

- the prediction study (Table I, Fig. 3) on each rung of the ladder of conditions (``ideal``,
  ``vrx``, ``rough``; docs/simulator.md);
- the leave-one-vessel-out study;
- the chase study against speed on ``ideal`` (3 to 5 m/s) and ``vrx`` (3 to 4.5 m/s);
- the paper's real-world scenarios: prediction on the land board at 3 and 5 m/s, and the chase
  (tracking and landing) on the land board at 3 and 5 m/s, the towed dinghy at 2 m/s and the
  4.5 m USV at 3 m/s;
- a small vehicle-interface study (:mod:`curvitrack.studies.vehicle_study`): the autopilot on
  the simulated vehicle interfaces at a short and a long response time.

Folders under the report's: ``prediction/`` (ideal), ``prediction-vrx/``, ``prediction-rough/``;
``chase-<speed>ms/`` (ideal) and ``vrx/chase-<speed>ms/``; ``real-world/<scenario>-<speed>ms/``
with ``prediction/`` and ``chase/``; ``vehicles/``. Every study runs on the one engine and keeps
its store in its folder (resumed by a second run, ``restart`` discards).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from curvitrack.configbase import build_config, merge_values
from curvitrack.sim.conditions import conditions
from curvitrack.studies import prediction_study
from curvitrack.studies.chase_study import (
    ChaseStudyConfig,
    ChaseStudyResult,
    run_chase_study,
    write_outputs,
)
from curvitrack.studies.chase_sweep import SweepPoint, run_speed_sweep, write_sweep_outputs
from curvitrack.studies.engine import Engine
from curvitrack.studies.generalization import (
    GeneralizationResult,
    GeneralizationSettings,
    run_generalization_study,
)
from curvitrack.studies.generalization import write_outputs as write_generalization_outputs
from curvitrack.studies.ladder import RUNGS, chase_values, prediction_values
from curvitrack.studies.prediction_cases import CaseSettings
from curvitrack.studies.session import StudyOptions
from curvitrack.studies.vehicle_study import (
    VehicleStudyConfig,
    VehicleStudyResult,
    run_vehicle_study,
)
from curvitrack.studies.vehicle_study import write_outputs as write_vehicle_outputs

#: vessel speeds of the chase study per rung [m/s], fixed before they were measured: from 3 m/s,
#: the paper's fastest water run, in 0.5 m/s steps to 5 m/s, the paper's fastest chase (on the
#: triangle the turn yaw rate is speed / 10 m); on ``vrx`` to 4.5 m/s, the goal's range.
CHASE_SPEEDS: dict[str, tuple[float, ...]] = {
    "ideal": (3.0, 3.5, 4.0, 4.5, 5.0),
    "vrx": (3.0, 3.5, 4.0, 4.5),
}
#: the paper's real-world tests as presets (sim/real_world.py): (scenario, speed [m/s])
REAL_WORLD_PREDICTION = (("land-board", 3.0), ("land-board", 5.0))
REAL_WORLD_CHASE = (
    ("land-board", 3.0),
    ("land-board", 5.0),
    ("towed-dinghy", 2.0),
    ("usv-5m", 3.0),
)


@dataclass(frozen=True)
class PredictionRun:
    """One prediction study, its settings and its written files."""

    settings: CaseSettings
    result: prediction_study.StudyResult
    files: dict[str, Path]


@dataclass(frozen=True)
class RealWorldChase:
    """One chase study on a real-world preset and its written files."""

    scenario: str
    speed: float
    result: ChaseStudyResult
    files: dict[str, Path]


def prediction_folder(out: Path, rung: str) -> Path:
    """The prediction study's folder on ``rung`` (``ideal``: ``prediction/``)."""
    return out / ("prediction" if rung == "ideal" else f"prediction-{rung}")


def real_world_folder(out: Path, scenario: str, speed: float) -> Path:
    """The folder of a real-world preset's studies at ``speed`` [m/s]."""
    return out / "real-world" / f"{scenario}-{speed:g}ms"


@dataclass(frozen=True)
class Reproduction:
    """Where ``reproduce``'s studies run: the report's folder ``out`` (each study in its own
    folder below it), the one ``engine``, whether to discard the stores (``restart``), show
    progress bars, and ``say`` what starts. Each method runs one part of the plan (module
    docstring) on the study fields ``values`` of the chosen size."""

    out: Path
    engine: Engine
    restart: bool
    progress: bool
    say: Callable[[str], None]

    def options(self, folder: Path, progress: bool | None = None) -> StudyOptions:
        """The study options of a study stored in ``folder``."""
        shown = self.progress if progress is None else progress
        return {"engine": self.engine, "out": folder, "restart": self.restart, "progress": shown}

    def prediction_ladder(self, values: dict) -> dict[str, PredictionRun]:
        """The prediction study on every rung (``values``: CaseSettings fields)."""
        runs = {}
        for rung in RUNGS:
            settings = build_config(
                CaseSettings, {**values, **prediction_values(conditions(rung))}, "reproduce sizes"
            )
            self.say(
                f"prediction study on `{rung}`: {settings.vessel}, {settings.duration:g} s ..."
            )
            runs[rung] = self._prediction(settings, prediction_folder(self.out, rung))
        return runs

    def real_world_prediction(self, values: dict) -> list[PredictionRun]:
        """The prediction study on the real-world presets of :data:`REAL_WORLD_PREDICTION`."""
        runs = []
        for scenario, speed in REAL_WORLD_PREDICTION:
            settings = build_config(
                CaseSettings, {**values, "real_world": scenario, "speed": speed}, "reproduce sizes"
            )
            self.say(f"prediction study on `{scenario}` at {speed:g} m/s ...")
            folder = real_world_folder(self.out, scenario, speed) / "prediction"
            runs.append(self._prediction(settings, folder))
        return runs

    def _prediction(self, settings: CaseSettings, folder: Path) -> PredictionRun:
        result = prediction_study.run_prediction_study(
            settings, **self.options(folder, progress=False)
        )
        files = prediction_study.write_outputs(folder, result, settings)
        return PredictionRun(settings, result, files)

    def generalization(self, values: dict) -> tuple[GeneralizationResult, dict[str, Path]]:
        """The leave-one-vessel-out study (``values``: GeneralizationSettings fields)."""
        settings = build_config(GeneralizationSettings, values, "reproduce sizes")
        self.say(
            f"generalization study: each vessel left out, {settings.cases_per_vessel} cases of "
            f"{settings.duration:g} s per vessel, budget {settings.budget} ..."
        )
        folder = self.out / "generalization"
        result = run_generalization_study(
            settings, engine=self.engine, out=folder, restart=self.restart
        )
        return result, write_generalization_outputs(folder, result)

    def chase_rungs(self, values: dict) -> dict[str, tuple[list[SweepPoint], Path | None]]:
        """The chase study (``values``: ChaseStudyConfig fields) against speed on each rung of
        :data:`CHASE_SPEEDS`; per rung its points and the figure of all speeds (None for a
        single speed)."""
        sweeps = {}
        for rung, speeds in CHASE_SPEEDS.items():
            config = chase_config(values, rung)
            folder = self.out if rung == "ideal" else self.out / rung

            def announce(speed: float, rung: str = rung, config: ChaseStudyConfig = config) -> None:
                self.say(
                    f"chase study on `{rung}` at {speed:g} m/s: {config.attempts} attempts x "
                    f"{len(config.methods)} methods ..."
                )

            points = run_speed_sweep(
                config, speeds, folder, engine=self.engine, restart=self.restart,
                progress=self.progress, announce=announce,
            )  # fmt: skip
            figure = write_sweep_outputs(folder, points)["figure"] if len(points) > 1 else None
            sweeps[rung] = (points, figure)
        return sweeps

    def real_world_chases(self, values: dict) -> list[RealWorldChase]:
        """The chase study on each real-world preset of :data:`REAL_WORLD_CHASE` (ideal
        conditions)."""
        runs = []
        for scenario, speed in REAL_WORLD_CHASE:
            config = build_config(
                ChaseStudyConfig,
                merge_values(values, {"chase": {"scenario": scenario, "speed": speed}}),
                "reproduce sizes",
            )
            self.say(
                f"chase study on `{scenario}` at {speed:g} m/s: {config.attempts} attempts ..."
            )
            folder = real_world_folder(self.out, scenario, speed) / "chase"
            result = run_chase_study(config, **self.options(folder))
            runs.append(RealWorldChase(scenario, speed, result, write_outputs(folder, result)))
        return runs

    def vehicles(self, values: dict) -> tuple[VehicleStudyResult, dict[str, Path]]:
        """The vehicle-interface study (``values``: VehicleStudyConfig fields)."""
        config = build_config(VehicleStudyConfig, values, "reproduce sizes")
        self.say(
            f"vehicle study: {len(config.interfaces)} interfaces x {len(config.response_times)} "
            f"response times x {len(config.speeds)} speeds, {config.attempts} attempts each ..."
        )
        folder = self.out / "vehicles"
        result = run_vehicle_study(config, **self.options(folder))
        return result, write_vehicle_outputs(folder, result)


def chase_config(values: dict, rung: str) -> ChaseStudyConfig:
    """The chase study of the size's ``values`` on ``rung``."""
    return build_config(
        ChaseStudyConfig,
        merge_values(values, chase_values(conditions(rung))),
        "reproduce sizes",
    )
