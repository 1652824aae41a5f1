"""Typed configs of the simulated cameras and sensors, each number with its unit and source.

"Assumed" marks a number chosen by us as a plausible value without a measurement behind it; use
:func:`curvitrack.configbase.build_config` / ``load_config`` to override any of them from a dict or
a TOML file (errors name the field, e.g. ``apriltag.position_sigma_a``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from curvitrack.configbase import Config

_APRILTAG_FIT = (
    "least-squares fit of sigma(d) = a + b d^2 to the per-axis sigmas implied by the median 3D "
    "position errors measured (docs/sensors.md: 0.6/0.8/1.2/1.2/1.7/2.4 cm at 3..8 m; per-axis "
    "sigma = "
    "median / 1.538, the median of a 3-D isotropic Gaussian error norm); fit medians "
    "0.57/0.79/1.07/1.40/1.80/2.27 cm"
)


class CameraConfig(Config):
    """A downward-looking pinhole camera: field of view and detection range."""

    fov_wide_deg: float = Field(
        69.0,
        gt=0.0,
        lt=180.0,
        description=(
            "full field of view along the image's wide axis [deg]; Intel RealSense D435 colour "
            "sensor datasheet: 69 x 42 deg"
        ),
    )
    fov_narrow_deg: float = Field(
        42.0,
        gt=0.0,
        lt=180.0,
        description=(
            "full field of view along the image's narrow axis [deg]; RealSense D435 colour: 42 deg"
        ),
    )
    wide_axis: Literal["forward", "lateral"] = Field(
        "forward",
        description=(
            "UAV body axis along the wide image side (assumed: forward, the chase direction)"
        ),
    )
    max_range: float = Field(
        10.0,
        gt=0.0,
        description=(
            "maximum detection distance camera to marker centre [m]; assumed: a 0.5 m tag36h11 at "
            "fx 400 px is ~20 px wide at 10 m, above the ~10 px a detector needs (docs/sensors.md: "
            "errors measured up to 8 m)"
        ),
    )
    marker_size: float = Field(
        0.5,
        gt=0.0,
        description=(
            "side of the square marker [m]; the 0.5 m tag36h11 of the measurement (docs/sensors.md)"
        ),
    )
    require_corners: bool = Field(
        False,
        description=(
            "marker visible only when all four corners are in the image (else its centre suffices)"
        ),
    )


class FollowerCameraConfig(Config):
    """A UAV-borne camera that follows the deck without the closed loop (``simulate`` command)."""

    height_above_deck: float = Field(
        4.0,
        gt=0.0,
        description=(
            "camera height above the deck it follows [m]; assumed, a typical follow altitude"
        ),
    )
    velocity_time_constant: float = Field(
        0.7,
        gt=0.0,
        description=(
            "first-order lag of the camera's horizontal velocity behind the deck's [s]; assumed, "
            "the order of a tracking UAV's response: in tight turns the deck can leave the view"
        ),
    )
    position_time_constant: float = Field(
        1.0,
        gt=0.0,
        description="time constant of the position correction (x, y, z) [s]; assumed",
    )
    yaw_time_constant: float = Field(
        0.5,
        gt=0.0,
        description="first-order lag of the camera yaw behind the deck heading [s]; assumed",
    )


class PoseSensorConfig(Config):
    """A vision sensor measuring the deck pose: rate, latency, range-dependent noise, outliers.

    Noise per axis: sigma(d) = a + b d^2 with d the camera-to-marker distance [m].
    """

    rate: float = Field(gt=0.0, description="measurement rate [Hz]")
    latency: float = Field(ge=0.0, description="time from exposure to arrival [s]")
    position_sigma_a: float = Field(ge=0.0, description="position noise per axis at zero range [m]")
    position_sigma_b: float = Field(ge=0.0, description="growth of the position noise [m / m^2]")
    heading_sigma_a: float = Field(ge=0.0, description="heading noise at zero range [rad]")
    heading_sigma_b: float = Field(ge=0.0, description="growth of the heading noise [rad / m^2]")
    heading_outlier_probability: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description=("probability that a measurement's heading is an outlier [-]"),
    )
    heading_outlier_min: float = Field(0.0, ge=0.0, description="smallest outlier magnitude [rad]")
    heading_outlier_max: float = Field(0.0, ge=0.0, description="largest outlier magnitude [rad]")
    detection_probability: float = Field(
        1.0,
        ge=0.0,
        le=1.0,
        description=(
            "probability that a visible marker is detected [-]; assumed 1 (no random dropouts)"
        ),
    )
    camera: CameraConfig = Field(
        default_factory=CameraConfig, description="field of view and range"
    )

    @model_validator(mode="after")
    def _outlier_range(self) -> PoseSensorConfig:
        if self.heading_outlier_max < self.heading_outlier_min:
            raise ValueError("heading_outlier_max must be >= heading_outlier_min")
        return self


class AprilTagConfig(PoseSensorConfig):
    """AprilTag deck pose from the UAV's downward RealSense D435 colour camera."""

    rate: float = Field(
        30.0, gt=0.0, description="[Hz]; AprilTag pose of the deck at 30 Hz (docs/sensors.md)"
    )
    latency: float = Field(
        0.04,
        ge=0.0,
        description=(
            "[s]; assumed: one 33 ms frame plus the ~11 ms detection (docs/sensors.md), rounded"
        ),
    )
    position_sigma_a: float = Field(0.0019, ge=0.0, description=f"[m]; {_APRILTAG_FIT}")
    position_sigma_b: float = Field(0.0002, ge=0.0, description=f"[m / m^2]; {_APRILTAG_FIT}")
    heading_sigma_a: float = Field(
        0.0,
        ge=0.0,
        description=(
            "[rad]; fit of sigma(d) = a + b d^2 through the median rotation errors "
            "(docs/sensors.md) "
            "0.5 deg at 3 m and 3.6 deg at 8 m, taken as median |heading error| = 0.674 sigma "
            "(a fit to -0.01 deg, "
            "set to 0)"
        ),
    )
    heading_sigma_b: float = Field(
        0.00146,
        ge=0.0,
        description=(
            "[rad / m^2]; same fit: 0.0836 deg/m^2, i.e. sigma 0.75 deg at 3 m and 5.3 deg at 8 m"
        ),
    )
    heading_outlier_probability: float = Field(
        0.01,
        ge=0.0,
        le=1.0,
        description=("[-]; assumed: the planar-pose-ambiguity outliers are rare (docs/sensors.md)"),
    )
    heading_outlier_min: float = Field(
        0.1745, ge=0.0, description="[rad]; 10 deg (docs/sensors.md)"
    )
    heading_outlier_max: float = Field(
        0.7854, ge=0.0, description="[rad]; 45 deg (docs/sensors.md)"
    )


def _uvdar_camera() -> CameraConfig:
    return CameraConfig(fov_wide_deg=120.0, fov_narrow_deg=90.0, max_range=15.0)


class UvdarConfig(PoseSensorConfig):
    """UVDAR (UltraViolet Direction And Ranging, Walter et al., RA-L 4(3), 2019) deck pose.

    UVDAR finds blinking UV LEDs with fisheye cameras; it is noisier and slower than AprilTag but
    sees wider and further. All numbers are assumed, of the order that Walter et al. report
    (decimetre errors at a few metres, growing with distance); its fisheye is approximated by a
    wide pinhole field of view.
    """

    rate: float = Field(10.0, gt=0.0, description="[Hz]; assumed")
    latency: float = Field(0.05, ge=0.0, description="[s]; assumed")
    position_sigma_a: float = Field(0.1, ge=0.0, description="[m]; assumed (decimetre noise)")
    position_sigma_b: float = Field(0.003, ge=0.0, description="[m / m^2]; assumed: 0.15 m at 4 m")
    heading_sigma_a: float = Field(0.087, ge=0.0, description="[rad]; assumed 5 deg")
    heading_sigma_b: float = Field(0.0005, ge=0.0, description="[rad / m^2]; assumed")
    camera: CameraConfig = Field(
        default_factory=_uvdar_camera,
        description=("assumed 120 x 90 deg pinhole approximation of UVDAR's fisheye, 15 m range"),
    )


class GnssConfig(Config):
    """GNSS position of the deck centre, communicated from the vessel."""

    rate: float = Field(10.0, gt=0.0, description="[Hz]; assumed, typical RTK receiver output rate")
    latency: float = Field(
        0.15,
        ge=0.0,
        description=(
            "[s]; assumed: receiver latency plus radio link, within the 100-200 ms of the brief"
        ),
    )
    sigma_horizontal: float = Field(
        0.02,
        ge=0.0,
        description=(
            "position noise per horizontal axis [m]; assumed RTK-fixed (u-blox ZED-F9P datasheet: "
            "0.01 m + 1 ppm CEP). A standard single-point fix is ~1.5 m"
        ),
    )
    sigma_vertical: float = Field(
        0.03, ge=0.0, description=("vertical noise [m]; assumed RTK-fixed, ~1.5 x horizontal")
    )


class ImuConfig(Config):
    """Vessel IMU/AHRS output, communicated from the vessel.

    Numbers are assumed, of the order of a MEMS AHRS datasheet (e.g. VectorNav VN-100: 0.5 deg
    roll/pitch, 2 deg magnetic heading). No biases are modelled.
    """

    rate: float = Field(100.0, gt=0.0, description="[Hz]; assumed")
    latency: float = Field(0.15, ge=0.0, description="[s]; assumed, communicated like the GNSS")
    sigma_roll_pitch: float = Field(0.0087, ge=0.0, description="[rad]; assumed 0.5 deg")
    sigma_heading: float = Field(0.035, ge=0.0, description="[rad]; assumed 2 deg")
    sigma_rate: float = Field(0.005, ge=0.0, description="angular-rate noise [rad/s]; assumed")
    sigma_acceleration: float = Field(0.05, ge=0.0, description="[m/s^2]; assumed")


class SensorSuiteConfig(Config):
    """The simulated sensors of the deck, one table each (their names are
    :data:`~curvitrack.prediction.measurements.SENSOR_NAMES`): the UAV's AprilTag camera and
    UVDAR, and the vessel's GNSS and IMU."""

    apriltag: AprilTagConfig = Field(default_factory=AprilTagConfig)
    uvdar: UvdarConfig = Field(default_factory=UvdarConfig)
    gnss: GnssConfig = Field(default_factory=GnssConfig)
    imu: ImuConfig = Field(default_factory=ImuConfig)
