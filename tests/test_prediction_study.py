"""Tuning search and prediction study on small inputs."""

import json
import math

import pytest

from curvitrack.errors import InputError
from curvitrack.studies.prediction_cases import CaseSettings
from curvitrack.studies.prediction_study import run_prediction_study, write_outputs
from curvitrack.studies.tuning import TUNABLE, TUNING_CASES, coordinate_search, tune_method


def test_coordinate_search_finds_the_minimum_of_a_log_space_bowl():
    target = {"a": 0.3, "b": 8.0}

    def cost(p):
        return sum(math.log(p[k] / target[k]) ** 2 for k in p)

    best, value, evaluations, history = coordinate_search(cost, {"a": 1.0, "b": 1.0}, budget=60)
    assert evaluations <= 60 and len(history) == evaluations
    assert value < cost({"a": 1.0, "b": 1.0})
    for name in target:
        assert abs(math.log(best[name] / target[name])) < math.log(1.5)


def test_tuning_never_sees_the_evaluation_scenario_and_tunes_every_method():
    assert all(scenario != "figure8" for scenario, _ in TUNING_CASES)
    assert all(seed != 7 for _, seed in TUNING_CASES)
    assert set(TUNABLE) == {"curvitrack", "lkf12", "ukf3d"}
    assert "lateral_drag_per_s" in TUNABLE["curvitrack"]
    with pytest.raises(InputError):
        tune_method("kalman", [], CaseSettings(), budget=3)


def test_study_writes_table_figure_and_json(tmp_path):
    settings = CaseSettings(duration=40.0, warmup_s=10.0, every_s=0.5)
    result = run_prediction_study(settings, methods=("curvitrack", "lkf12"))
    written = write_outputs(tmp_path, result, settings)
    assert all(path.exists() and path.stat().st_size > 0 for path in written.values())
    data = json.loads((tmp_path / "results.json").read_text())
    assert set(data["horizons"]) == {"1", "2"}
    assert set(data["apriltag_only"]["1"]) == {"lkf12"}
    for horizon in ("1", "2"):
        for method in ("curvitrack", "lkf12"):
            stats = data["horizons"][horizon][method]
            assert set(stats) == {"mean", "max", "std"}
            assert 0 < stats["mean"] <= stats["max"]
    assert data["horizons"]["2"]["curvitrack"]["mean"] > data["horizons"]["1"]["curvitrack"]["mean"]
    assert "| 1 s | curvitrack |" in (tmp_path / "table.md").read_text()


def test_sideslip_measures_a_steady_crab_and_its_correction_removes_it():
    import numpy as np

    from curvitrack.io.poselog import PoseLog
    from curvitrack.studies.realdata_study import sideslip, with_heading_offset

    t = np.arange(0.0, 60.0, 0.2)
    angle = 0.1 * t
    course = angle  # moving along a 15 m circle at 1.5 m/s ...
    log = PoseLog(
        t=t,
        x=15 * np.sin(angle),
        y=15 - 15 * np.cos(angle),
        z=0 * t,
        heading=course - np.radians(12.0),
    )  # ... with the hull pointing 12 deg inside
    slip = sideslip(log)
    assert abs(slip.median_deg - 12.0) < 0.5 and slip.spread_deg < 0.5
    assert abs(sideslip(with_heading_offset(log, slip.median_deg)).median_deg) < 0.5


def test_realdata_study_scores_a_log_and_every_thins_the_issue_times(tmp_path):
    import numpy as np

    from curvitrack.io.poselog import PoseLog, write_pose_log
    from curvitrack.studies.realdata_study import run_realdata_study

    t = np.arange(0.0, 40.0, 0.2)
    angle = 0.1 * t
    log = PoseLog(t=t, x=15 * np.sin(angle), y=15 - 15 * np.cos(angle), z=0 * t, heading=angle)
    path = tmp_path / "circle.csv"
    write_pose_log(path, log)
    every_row, thinned = (
        run_realdata_study([path], [1.0], warmup_s=5.0, every_s=every, methods=("curvitrack",))
        for every in (0.0, 1.0)
    )
    counts = [r["circle"]["stats"]["curvitrack"][1.0].count for r in (every_row, thinned)]
    assert counts[0] > 4 * counts[1] > 0
    assert every_row["circle"]["stats"]["curvitrack"][1.0].mean < 0.5


def test_rounded_positions_count_as_noise_and_lengthen_the_course_chords():
    import numpy as np

    from curvitrack.io.poselog import PoseLog
    from curvitrack.studies.realdata_study import estimate_pose_noise, sideslip

    t = np.arange(0.0, 200.0, 0.1)
    angle = 0.01 * t
    x, y = 800 * np.sin(angle), 800 - 800 * np.cos(angle)  # 8 m/s on an 800 m circle
    step = 10.0
    log = PoseLog(
        t=t,
        x=np.round(x / step) * step,
        y=np.round(y / step) * step,
        z=0 * t,
        heading=angle,
        extras={"position_resolution": np.full(len(t), step)},
    )
    assert estimate_pose_noise(log).position_std >= step / np.sqrt(12.0) - 1e-9
    slip = sideslip(log)
    assert abs(slip.median_deg) < 1.0 and slip.p90_abs_deg < 3.0
    unmarked = PoseLog(t=log.t, x=log.x, y=log.y, z=log.z, heading=log.heading)
    assert estimate_pose_noise(unmarked).position_std < 0.01  # the staircase hides its rounding


def test_study_overrides_reach_only_the_named_method():
    settings = CaseSettings(duration=30.0, warmup_s=10.0, every_s=0.5)
    methods = ("curvitrack", "lkf12")
    default = run_prediction_study(settings, methods=methods)
    changed = run_prediction_study(
        settings, methods=methods, overrides={"curvitrack": {"lateral_drag_per_s": 0.0}}
    )
    assert changed.stats[1.0]["curvitrack"].mean != default.stats[1.0]["curvitrack"].mean
    assert changed.stats[1.0]["lkf12"] == default.stats[1.0]["lkf12"]
