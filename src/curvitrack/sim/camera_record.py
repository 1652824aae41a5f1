"""The per-frame record of a chase's AprilTag camera (:class:`CameraFrames`, in
``ChaseResult.camera_frames``), in both camera modes (``ChaseConfig.camera``).

One row per camera frame (``sensor_suite.apriltag.rate``), whether or not it gave a measurement:
the deck's true pose and the UAV's true state at the frame's stamp, what was measured (NaN when
dropped) and why a frame was dropped. In ``"render"`` mode the measurement, the drop reason
(:data:`~curvitrack.perception.deck_pose.DROP_REASONS`), the reprojection error and the ambiguity
rule are the :class:`~curvitrack.perception.pipeline.MarkerPipeline`'s; in ``"model"`` mode they
are the noise model's (:data:`MODEL_DROP_REASONS`; no reprojection error, no rule). The geometry
columns (range, the deck's place in the image) are computed the same way in both modes, with
``ChaseConfig.camera_chain``'s camera and mount; ``model_visible`` is the noise model's field of
view and range check (``sensor_suite.apriltag.camera``) in both.

Recording costs a few microseconds a frame and draws no random numbers.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from curvitrack.geometry import wrap_to_pi
from curvitrack.prediction.measurements import PoseMeasurement
from curvitrack.sim.camera import CameraPose, PinholeCamera

if TYPE_CHECKING:
    from curvitrack.sim.chase_config import ChaseConfig
    from curvitrack.sim.chase_world import ChaseWorld
    from curvitrack.sim.sensors import DeckState

F64 = NDArray[np.float64]

#: the noise model's drop reasons (``"model"`` mode), beside the pipeline's (``"render"``)
MODEL_DROP_REASONS: dict[str, str] = {
    "out_of_view": "the noise model's field-of-view and range check failed "
    "(sensor_suite.apriltag.camera)",
    "model_dropout": "in view, lost to the noise model's detection_probability",
}

#: the numeric columns of a row, in :class:`CameraFrames` order
_NUMBERS = (
    "t", "stamp", "truth_x", "truth_y", "truth_z", "truth_heading", "measured_x", "measured_y",
    "measured_z", "measured_heading", "range", "image_u", "image_v", "tilt_deg", "uav_speed",
    "deck_speed", "reprojection_error_px", "arrival",
)  # fmt: skip
_NAN4 = (math.nan,) * 4


@dataclass(frozen=True)
class FrameScene:
    """The truth of one frame at its stamp (world ENU, SI units)."""

    t: float  #: frame time, the end of the exposure [s]
    stamp: float  #: the measurement's time [s] (render: mid-exposure; model: ``t``)
    uav_position: F64  #: the UAV's true position (3,) [m] at ``stamp``
    uav_rotation: F64  #: its true R_wb (3, 3) at ``stamp``
    deck: tuple[float, float, float, float]  #: the deck's true x, y, z [m], heading [rad]
    uav_speed: float  #: the UAV's horizontal speed [m/s]
    deck_speed: float  #: the deck's horizontal speed [m/s]


@dataclass(frozen=True)
class FrameOutcome:
    """What one frame gave: the measurement or the drop reason, and the detection's details."""

    measurement: PoseMeasurement | None
    #: why there is no measurement; "" when measured, and for a noise-model frame, whose reason
    #: the recorder takes from the model's own check (:data:`MODEL_DROP_REASONS`)
    reason: str = ""
    reprojection_error_px: float = math.nan  #: of the chosen pose candidate (render)
    decided_by: str = ""  #: the ambiguity rule that chose it (render)
    tags: int = 0  #: the layout's tags the pose was solved from (render)


@dataclass(frozen=True)
class CameraFrames:
    """One row per AprilTag camera frame of a chase (module docstring); (N,) arrays unless said.

    Attributes:
        mode: ``"model"`` or ``"render"`` (``ChaseConfig.camera``).
        t: frame time, the end of the exposure [s]; stamp: the measurement's time [s] (render:
            mid-exposure; model: ``t``); arrival: when it reached the autopilot [s] (NaN if
            dropped).
        detected: the frame gave a measurement; reason: why not ("" when it did; render:
            :data:`~curvitrack.perception.deck_pose.DROP_REASONS`, model:
            :data:`MODEL_DROP_REASONS`).
        truth: (N, 4) the deck's true x, y, z [m] (the landing point) and heading [rad] at the
            stamp; measured: (N, 4) the measurement as the autopilot got it (through the UAV's
            state estimate), NaN when dropped.
        range: camera (camera_chain.mount's optical centre) to the deck origin [m].
        image: (N, 2) the deck origin's pixel (u, v) in camera_chain's image (NaN behind the
            camera); in_view: it lies inside the image.
        model_visible: the noise model's field-of-view and range check passed (both modes).
        tilt_deg: the UAV's tilt, body z from world z [deg]; uav_speed, deck_speed: horizontal
            speeds [m/s].
        reprojection_error_px: RMS corner error of the chosen pose [px] (NaN: model mode, or
            no pose solved); decided_by: the ambiguity rule ("" when none); tags: tags used.
    """

    mode: str
    t: F64
    stamp: F64
    arrival: F64
    detected: NDArray[np.bool_]
    reason: NDArray[np.str_]
    truth: F64
    measured: F64
    range: F64
    image: F64
    in_view: NDArray[np.bool_]
    model_visible: NDArray[np.bool_]
    tilt_deg: F64
    uav_speed: F64
    deck_speed: F64
    reprojection_error_px: F64
    decided_by: NDArray[np.str_]
    tags: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.t)

    @property
    def detection_rate(self) -> float:
        """Share of frames with a measurement (NaN without frames)."""
        return float(self.detected.mean()) if len(self) else math.nan

    def position_error(self) -> F64:
        """|measured - truth| of the position [m] per frame (NaN when dropped)."""
        return np.asarray(np.linalg.norm(self.measured[:, :3] - self.truth[:, :3], axis=1))

    def heading_error(self) -> F64:
        """measured - true heading [rad], wrapped, per frame (NaN when dropped)."""
        return np.asarray(wrap_to_pi(self.measured[:, 3] - self.truth[:, 3]), dtype=float)

    def drop_counts(self) -> dict[str, int]:
        """Dropped frames by reason."""
        return dict(Counter(self.reason[~self.detected].tolist()))

    def columns(self) -> dict[str, NDArray]:
        """The record as flat named columns (a CSV's: ``simulate --uav``'s camera.csv)."""
        out: dict[str, NDArray] = {"t": self.t, "stamp": self.stamp, "arrival": self.arrival}
        out["detected"], out["reason"] = self.detected.astype(int), self.reason
        for prefix, values in (("truth", self.truth), ("measured", self.measured)):
            for i, name in enumerate(("x", "y", "z", "heading")):
                out[f"{prefix}_{name}"] = values[:, i]
        out |= {"range": self.range, "image_u": self.image[:, 0], "image_v": self.image[:, 1]}
        out |= {
            "in_view": self.in_view.astype(int),
            "model_visible": self.model_visible.astype(int),
        }
        out |= {"tilt_deg": self.tilt_deg, "uav_speed": self.uav_speed}
        out |= {"deck_speed": self.deck_speed, "reprojection_error_px": self.reprojection_error_px}
        return out | {"decided_by": self.decided_by, "tags": self.tags}


class CameraRecorder:
    """Collects :class:`CameraFrames` rows during a chase (appended per frame, arrays at the
    end)."""

    def __init__(self, config: ChaseConfig) -> None:
        chain = config.camera_chain
        self.mode = config.camera
        self._model_camera = PinholeCamera(config.sensor_suite.apriltag.camera)
        i = chain.intrinsics
        self._pinhole = (i.fx, i.fy, i.cx, i.cy, i.width, i.height)
        self._distortion = tuple(float(c) for c in i.distortion)
        self._r_bc = chain.mount.rotation()
        self._t_bc = np.asarray(chain.mount.translation, dtype=float)
        self._numbers: list[tuple[float, ...]] = []
        self._flags: list[tuple[bool, bool, bool]] = []  # detected, in_view, model_visible
        self._text: list[tuple[str, str]] = []  # reason, decided_by
        self._tags: list[int] = []

    def add(self, scene: FrameScene, outcome: FrameOutcome) -> None:
        """One frame's row."""
        rotation, position = scene.uav_rotation, scene.uav_position
        x, y, z, heading = scene.deck
        deck = np.array([x, y, z])
        seen = self._model_camera.marker_visible(
            CameraPose(position=position, rotation=rotation), deck, heading
        )[0]
        # the deck origin in the optical frame: R_bc^T (R_wb^T (p_d - p_wb) - t_bc)
        camera = self._r_bc.T @ (rotation.T @ (deck - position) - self._t_bc)
        u, v, in_view = self._pixel(camera)
        m = outcome.measurement
        reason = outcome.reason
        if m is None and not reason:  # a noise-model frame: its own check says why
            reason = "model_dropout" if seen[0] else "out_of_view"
        measured = _NAN4 if m is None else (m.x, m.y, m.z, m.heading)
        arrival = math.nan if m is None else (m.t if m.t_received is None else m.t_received)
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(rotation[2, 2])))))
        self._numbers.append(
            (scene.t, scene.stamp, x, y, z, heading, *measured, math.sqrt(float(camera @ camera)),
             u, v, tilt, scene.uav_speed, scene.deck_speed, outcome.reprojection_error_px,
             arrival)
        )  # fmt: skip
        self._flags.append((m is not None, in_view, bool(seen[0])))
        self._text.append((reason, outcome.decided_by))
        self._tags.append(outcome.tags)

    def _pixel(self, camera: F64) -> tuple[float, float, bool]:
        """The pixel (u, v) of an optical-frame point (plumb_bob distortion) and whether it is
        inside the image; NaN and False behind the camera."""
        depth = float(camera[2])
        if depth <= 0.0:
            return math.nan, math.nan, False
        fx, fy, cx, cy, width, height = self._pinhole
        a, b = float(camera[0]) / depth, float(camera[1]) / depth
        k1, k2, p1, p2, k3 = self._distortion
        r2 = a * a + b * b
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        ad = a * radial + 2.0 * p1 * a * b + p2 * (r2 + 2.0 * a * a)
        bd = b * radial + p1 * (r2 + 2.0 * b * b) + 2.0 * p2 * a * b
        u, v = fx * ad + cx, fy * bd + cy
        return u, v, (-0.5 <= u <= width - 0.5 and -0.5 <= v <= height - 0.5)

    def frames(self) -> CameraFrames:
        """The rows so far as a :class:`CameraFrames`."""
        numbers = np.asarray(self._numbers, dtype=float).reshape(-1, len(_NUMBERS))
        flags = np.asarray(self._flags, dtype=bool).reshape(-1, 3)
        text = np.asarray(self._text, dtype=str).reshape(-1, 2)
        column = {name: numbers[:, i] for i, name in enumerate(_NUMBERS)}
        return CameraFrames(
            mode=self.mode, t=column["t"], stamp=column["stamp"], arrival=column["arrival"],
            detected=flags[:, 0], reason=text[:, 0], truth=numbers[:, 2:6],
            measured=numbers[:, 6:10], range=column["range"],
            image=np.column_stack([column["image_u"], column["image_v"]]), in_view=flags[:, 1],
            model_visible=flags[:, 2], tilt_deg=column["tilt_deg"],
            uav_speed=column["uav_speed"], deck_speed=column["deck_speed"],
            reprojection_error_px=column["reprojection_error_px"], decided_by=text[:, 1],
            tags=np.asarray(self._tags, dtype=np.int64),
        )  # fmt: skip


def model_frame(world: ChaseWorld, deck: DeckState, camera: CameraPose) -> FrameScene:
    """The scene of a noise-model frame at the world's time (its stamp): the deck's and the
    UAV's true states now, as the frame read them (``deck``: :meth:`ChaseWorld.deck_truth`,
    ``camera``: :meth:`ChaseWorld.camera_pose`)."""
    velocity = world.uav.velocity
    vx, vy = world.vessel.velocity_world
    rotation = camera.rotation if camera.rotation is not None else np.eye(3)
    return FrameScene(
        t=world.t, stamp=world.t, uav_position=camera.position, uav_rotation=rotation,
        deck=(float(deck.x), float(deck.y), float(deck.z), float(deck.heading)),
        uav_speed=math.hypot(float(velocity[0]), float(velocity[1])),
        deck_speed=math.hypot(vx, vy),
    )  # fmt: skip
