"""The rendered camera chain of a chase (``ChaseConfig.camera = "render"``): the camera, its
mount, the deck's markers, the renderer, the detector and the time the detection takes.

The noise model (``ChaseConfig.camera = "model"``, the default) uses none of this: its camera is
``ChaseConfig.sensor_suite.apriltag``. In both modes ``sensor_suite.apriltag.rate`` is the frame
rate; the per-frame record (:class:`~curvitrack.sim.camera_record.CameraFrames`) projects the
deck into this chain's image in both modes.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.perception.camera_model import CameraIntrinsics, CameraMount
from curvitrack.perception.detector import DetectorConfig
from curvitrack.perception.marker_layout import MarkerLayout
from curvitrack.sim.camera_render_config import RenderConfig, binned_intrinsics

#: the AprilTag camera of a chase: the noise model, or images rendered and detected
CameraMode = Literal["model", "render"]
CAMERA_MODES: tuple[CameraMode, ...] = ("model", "render")
#: the default camera's binning in the loop (N x N pixels averaged; intrinsics' description)
LOOP_BINNING = 2


class CameraChainConfig(Config):
    """Camera, mount, marker layout, renderer, detector and processing latency of the rendered
    camera in the loop (docs/simulator.md, "The rendered camera in the loop")."""

    intrinsics: CameraIntrinsics = Field(
        default_factory=lambda: binned_intrinsics(CameraIntrinsics(), LOOP_BINNING),
        description="the camera's pinhole model; default the Basler-class camera of "
        "docs/perception.md ('The default camera') read out 2 x 2 binned, 800 x 600 px with fx "
        "581.5 px: rendering and detecting a frame then fit in one 30 Hz frame on one core "
        "(`curvitrack bench camera`), at full resolution they do not",
    )
    mount: CameraMount = Field(
        default_factory=CameraMount, description="the optical frame in the UAV's body frame"
    )
    layout: MarkerLayout = Field(
        default_factory=MarkerLayout, description="the deck's AprilTag bundle (rendered, detected)"
    )
    render: RenderConfig = Field(
        default_factory=lambda: RenderConfig().binned(LOOP_BINNING),
        description="scene, exposure (render.exposure_time), noise of the rendered image",
    )
    detector: DetectorConfig = Field(
        default_factory=DetectorConfig, description="the AprilTag detector and its pose checks"
    )
    processing_latency: float = Field(
        0.0385,
        ge=0.0,
        le=1.0,
        description="time from the end of the exposure to the measurement's arrival at the "
        "autopilot [s] (read-out, transfer, detection); 0.0385: the noise model's apriltag."
        "latency 0.04 s (one 33 ms frame + ~11 ms detection) from the mid-exposure stamp, less "
        "the half of the default 3 ms exposure after it, so both modes deliver a frame equally "
        "late and differ only in what they measure",
    )
