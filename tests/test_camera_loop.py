"""The AprilTag camera in the chase loop: the rendered camera and the real detector
(``ChaseConfig.camera = "render"``), the noise model left as it was, and the per-frame record."""

from __future__ import annotations

import math
from importlib.util import find_spec

import numpy as np
import pytest

from curvitrack.configbase import build_config
from curvitrack.errors import InputError
from curvitrack.perception.deck_pose import DROP_REASONS
from curvitrack.sim.camera_record import MODEL_DROP_REASONS, CameraFrames
from curvitrack.sim.chase_config import ChaseConfig
from curvitrack.sim.closed_loop import run_chase

needs_camera = pytest.mark.skipif(
    find_spec("cv2") is None or find_spec("pupil_apriltags") is None,
    reason="the camera extra (OpenCV, pupil-apriltags) is not installed",
)

#: a short FOLLOW at 3 m/s: the UAV starts above the deck with its velocity
FOLLOW = {"scenario": "straight", "speed": 3.0, "uav_start": "following", "duration": 2.0}


@pytest.fixture(scope="module")
def rendered():
    config = build_config(ChaseConfig, {**FOLLOW, "camera": "render"}, source="test")
    return config, run_chase(config, "curvitrack", seed=1)


@needs_camera
def test_a_rendered_follow_detects_the_deck_close_to_the_truth(rendered):
    config, r = rendered
    frames = r.camera_frames
    assert isinstance(frames, CameraFrames) and frames.mode == "render"
    assert len(frames) == r.frames > 50 and frames.detected.sum() == r.measurements
    assert frames.detection_rate > 0.95 and frames.in_view.all()
    assert np.nanmedian(frames.position_error()) < 0.02  # [m]
    assert math.degrees(np.nanmedian(np.abs(frames.heading_error()))) < 1.0
    assert (
        np.nanmax(frames.reprojection_error_px)
        < config.camera_chain.detector.max_reprojection_error_px
    )
    assert set(frames.decided_by[frames.detected]) <= {"only_candidate", "up_prior",
                                                       "error_override", "lower_error"}  # fmt: skip
    # stamped at mid-exposure, arriving processing_latency after the exposure's end
    e = config.camera_chain.render.exposure_time
    np.testing.assert_allclose(frames.stamp, frames.t - e / 2)
    arrived = frames.arrival[frames.detected]
    latency = config.camera_chain.processing_latency
    np.testing.assert_allclose(arrived, frames.t[frames.detected] + latency)
    # the rendered camera flies the follow as the noise model does
    assert r.contact is None and not r.failures and set(r.mode[5:]) == {"follow"}
    assert r.distance.max() < 0.3 and np.isfinite(r.command).all()
    # the range is the camera's height above the deck, the deck near the image's centre
    height = config.mission.follow_height + config.mission.gear_height + 0.1  # mount: 0.1 m
    assert np.median(frames.range) == pytest.approx(height, abs=0.3)
    camera = config.camera_chain.intrinsics
    assert np.abs(frames.image - [camera.cx, camera.cy]).max() < 0.2 * camera.width


def test_the_noise_model_is_the_default_and_unchanged():
    absent = build_config(ChaseConfig, FOLLOW, source="test")
    model = build_config(ChaseConfig, {**FOLLOW, "camera": "model"}, source="test")
    assert absent.camera == "model" and absent == model
    a, b = (run_chase(config, "curvitrack", seed=4) for config in (absent, model))
    for name in ("t", "uav", "deck", "command", "marker_age"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (a.mode, a.measurements, a.frames) == (b.mode, b.measurements, b.frames)


def test_the_noise_models_frames_are_recorded_as_the_autopilot_got_them():
    config = build_config(
        ChaseConfig,
        {**FOLLOW, "localisation": {"position_sigma": 0.2, "attitude_sigma_deg": 1.0}},
        source="test",
    )
    r = run_chase(config, "curvitrack", seed=2)
    frames = r.camera_frames
    assert frames is not None and frames.mode == "model" and len(frames) == r.frames
    assert frames.detected.sum() == r.measurements
    np.testing.assert_array_equal(frames.stamp, frames.t)
    assert np.isnan(frames.reprojection_error_px).all() and set(frames.decided_by) == {""}
    assert set(frames.reason[~frames.detected]) <= set(MODEL_DROP_REASONS)
    assert (frames.model_visible >= frames.detected).all()
    # through the localisation error: decimetres off, not the model's millimetres
    error = frames.position_error()[frames.detected]
    assert 0.02 < np.median(error) < 1.0
    columns = frames.columns()
    assert {len(values) for values in columns.values()} == {len(frames)}
    latency = config.sensor_suite.apriltag.latency
    np.testing.assert_allclose(frames.arrival[frames.detected], frames.t[frames.detected] + latency)


def test_an_unknown_camera_is_an_error_naming_the_field():
    with pytest.raises(InputError, match=r"camera: .*'model' or 'render'"):
        build_config(ChaseConfig, {"camera": "fisheye"}, source="test")
    with pytest.raises(InputError, match=r"camera_chain\.processing_latency"):
        build_config(ChaseConfig, {"camera_chain": {"processing_latency": -1.0}}, source="test")


@needs_camera
def test_a_rendered_camera_without_the_deck_in_view_drops_with_reasons():
    # the UAV hovers 15 m ahead of the deck: the deck never enters the image
    values = {**FOLLOW, "uav_start": "ahead", "uav_start_lead": 15.0, "duration": 1.5}
    r = run_chase(
        build_config(ChaseConfig, {**values, "camera": "render"}, source="t"), "curvitrack", 3
    )
    frames = r.camera_frames
    assert frames is not None and len(frames) == r.frames > 30
    assert r.measurements == 0 and not frames.detected.any() and not frames.in_view.any()
    assert set(frames.reason) <= set(DROP_REASONS) and frames.drop_counts()["no_detection"] > 0
    assert np.isnan(frames.measured).all() and np.isfinite(frames.truth).all()
    assert np.isfinite(r.command).all() and np.isfinite(r.uav).all()


def test_the_camera_option_needs_the_uav_and_the_extra(tmp_path, monkeypatch, capsys):
    from curvitrack.cli import main
    from curvitrack.cli.camera_options import check_camera
    from curvitrack.perception import _optional

    base = ["simulate", "--scenario", "triangle", "--speed", "1", "--duration", "1", "--quiet"]
    assert main([*base, "--out", str(tmp_path / "a"), "--camera", "render"]) == 2
    assert "--camera needs --uav" in capsys.readouterr().err

    def missing(module, purpose):
        raise InputError(f"{purpose} needs {module!r}: pip install curvitrack[camera]")

    monkeypatch.setattr(_optional, "_require", missing)
    check_camera("model")  # the noise model needs neither
    with pytest.raises(InputError, match=r"camera 'render' .*pip install curvitrack\[camera\]"):
        check_camera("render")
    argv = [*base, "--out", str(tmp_path / "b"), "--uav", "--camera", "render"]
    assert main(argv) == 2 and "pip install curvitrack[camera]" in capsys.readouterr().err


@needs_camera
def test_simulate_uav_writes_the_camera_record(tmp_path):
    import json

    from curvitrack.cli import main
    from curvitrack.io.table import read_table

    out = tmp_path / "run"
    argv = ["simulate", "--scenario", "triangle", "--vessel", "fast", "--speed", "3"]
    argv += ["--duration", "1", "--quiet", "--out", str(out), "--uav", "--camera", "render"]
    assert main(argv) == 0
    assert json.loads((out / "run.json").read_text())["camera"] == "render"
    columns, _ = read_table(out / "camera.csv", ["t", "detected", "measured_x", "truth_x"])
    assert len(columns["t"]) == 31 and columns["detected"].all()
    assert np.abs(columns["measured_x"] - columns["truth_x"]).max() < 0.05
