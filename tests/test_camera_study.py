"""``study camera``: its statistics on frames with known answers, the refit recovering a known
noise law, and a tiny end-to-end run in both camera modes (real renderer and detector)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from curvitrack.cli import cli
from curvitrack.configbase import build_config, load_config
from curvitrack.errors import InputError
from curvitrack.perception.camera_model import CameraIntrinsics
from curvitrack.studies.camera_statistics import (
    NORM_MEDIAN_PER_SIGMA,
    FrameSample,
    burst_lengths,
    chain_statistics,
    refit_model,
)
from curvitrack.studies.camera_study import CameraStudyConfig
from curvitrack.studies.chase_study import ChaseStudyConfig


def sample(detected, in_view=None, flight=None):
    detected = np.asarray(detected, dtype=bool)
    n = len(detected)
    seen = np.ones(n, bool) if in_view is None else np.asarray(in_view, dtype=bool)
    errors = np.where(detected, 0.01, np.nan)
    return FrameSample(
        range=np.full(n, 3.0), position_error=errors, heading_error=errors,
        detected=detected, in_view=seen,
        tilt_deg=np.zeros(n), uav_speed=np.zeros(n),
        flight=np.zeros(n, np.int64) if flight is None else np.asarray(flight),
    )  # fmt: skip


def test_dropout_bursts_are_runs_of_lost_frames_in_view_within_one_flight():
    s = sample([1, 0, 0, 1, 0, 1, 1, 0, 0, 0], flight=[0, 0, 0, 0, 0, 0, 0, 1, 1, 1])
    assert burst_lengths(s).tolist() == [2, 1, 3]
    out_of_view = sample([1, 0, 0, 0, 1], in_view=[1, 1, 0, 1, 1])  # leaving the view ends one
    assert burst_lengths(out_of_view).tolist() == [1, 1]
    split = sample([0, 0, 0, 0], flight=[0, 0, 1, 1])  # a new flight starts a new burst
    assert burst_lengths(split).tolist() == [2, 2]


def test_statistics_count_detections_in_view_and_heading_outliers():
    s = sample([1, 1, 1, 0], in_view=[1, 1, 1, 1])
    s.heading_error[0] = math.radians(30.0)  # one of three detections is an outlier
    stats = chain_statistics(s, (3.0, 8.0), 0.5, math.radians(10.0))
    assert stats.detection_rate_in_view == pytest.approx(0.75)
    assert stats.outlier_rate == pytest.approx(1.0 / 3.0)
    assert stats.position_error_m[3.0] == pytest.approx(0.01)
    assert math.isnan(stats.position_error_m[8.0])  # no frame near 8 m
    assert (stats.bursts, stats.burst_max_frames) == (1, 1)


def test_the_refit_recovers_a_known_noise_law():
    rng = np.random.default_rng(3)
    ranges = rng.uniform(1.0, 9.0, 40_000)
    a, b = 0.002, 0.0004  # [m], [m / m^2]: sigma per axis
    sigma = a + b * ranges**2
    position = np.linalg.norm(rng.normal(size=(len(ranges), 3)) * sigma[:, None], axis=1)
    heading = rng.normal(size=len(ranges)) * (0.001 + 0.0002 * ranges**2)
    outliers = rng.random(len(ranges)) < 0.02
    heading[outliers] = rng.uniform(0.3, 0.6, outliers.sum())
    detected = rng.random(len(ranges)) < 0.9
    s = FrameSample(
        ranges, np.where(detected, position, np.nan), np.where(detected, heading, np.nan),
        detected, np.ones(len(ranges), bool), np.zeros(len(ranges)), np.zeros(len(ranges)),
        np.zeros(len(ranges), np.int64),
    )  # fmt: skip
    fit = refit_model(s, np.arange(0.0, 10.5, 0.5), math.radians(10.0), CameraIntrinsics(), 10.0)
    assert fit["position_sigma_a"] == pytest.approx(a, rel=0.15)
    assert fit["position_sigma_b"] == pytest.approx(b, rel=0.05)
    assert fit["heading_sigma_b"] == pytest.approx(0.0002, rel=0.1)
    assert fit["heading_outlier_probability"] == pytest.approx(0.02, abs=0.004)
    assert fit["detection_probability"] == pytest.approx(0.9, abs=0.01)
    assert 0.3 <= fit["heading_outlier_min"] < fit["heading_outlier_max"] <= 0.6
    wide, narrow = CameraIntrinsics().field_of_view_deg()
    assert fit["camera"] == {"fov_wide_deg": wide, "fov_narrow_deg": narrow, "max_range": 10.0}
    assert NORM_MEDIAN_PER_SIGMA == pytest.approx(1.538, abs=1e-3)


def test_the_config_names_a_bad_field():
    with pytest.raises(InputError, match="follow_heights"):
        build_config(CameraStudyConfig, {"follow_heights": [3.0, -1.0]})
    with pytest.raises(InputError, match="methods"):
        build_config(CameraStudyConfig, {"methods": ["no-such-predictor"]})


def test_a_tiny_study_flies_both_modes_refits_and_writes_its_report(tmp_path):
    settings = tmp_path / "camera.toml"
    settings.write_text(
        "flight_duration = 4.0\nfollow_heights = [2.9]\n"
        "[study]\nlanding_window = [3.0, 3.0]\nlanding_budget = 8.0\n"
    )
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, [
        "study", "camera", "--out", str(out), "--speeds", "3", "--attempts", "1",
        "--methods", "curvitrack", "--flights", "1", "--workers", "1", "--no-progress",
        "--config", str(settings), "--json",
    ])  # fmt: skip
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert set(report["modes"]) == {"model", "render", "model-refit"}
    render = report["modes"]["render"]
    assert render["frames"] > 100 and render["detection_rate_in_view"] > 0.9
    assert 0.0 < render["median_position_error_m"]["3"] < 0.05  # [m]
    assert report["refit"]["position_sigma_b"] >= 0.0
    assert report["landings"]["render"]["3"]["curvitrack"]["attempts"] == 1
    for name in ("camera.md", "camera.json", "refit.toml", "error_vs_range.png",
                 "example_frame.png"):  # fmt: skip
        assert (out / name).stat().st_size > 0, name
    refitted = load_config(ChaseStudyConfig, out / "refit.toml").chase.sensor_suite.apriltag
    assert refitted.position_sigma_b == report["refit"]["position_sigma_b"]
