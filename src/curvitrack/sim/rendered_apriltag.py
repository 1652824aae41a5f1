"""The AprilTag camera rendered and detected in the loop (``ChaseConfig.camera = "render"``).

At each camera frame time t (``sensor_suite.apriltag.rate``) :meth:`RenderedAprilTag.frame`:

1. renders the image (:class:`~curvitrack.sim.camera_render.DeckRenderer`,
   ``camera_chain``) exposed from t - e to t (e = ``camera_chain.render.exposure_time``), from
   the UAV's and the deck's TRUE poses at both ends. The world keeps no past states, so the
   poses at the exposure's start (and at its middle, the stamp) are extrapolated back from the
   current state: the UAV's position by its velocity, its attitude by its body rates, the deck's
   position by the vessel's velocity and the heave rate, its roll, pitch and heading by their
   rates (over e = 3 ms the error is far below a pixel);
2. runs :meth:`~curvitrack.perception.pipeline.MarkerPipeline.process` on it with the UAV's
   ESTIMATED pose at the stamp, the mid-exposure time t - e / 2: the true pose there seen
   through the UAV's localisation error (position + e_p, attitude R(delta) R_wb; the estimate
   the noise model's poses go through, :mod:`curvitrack.sim.localisation`), so the detected
   pose carries the localisation error as it does on a vehicle;
3. stamps the measurement at t - e / 2 and lets it arrive at t + ``processing_latency``; a
   frame without a measurement is a drop, counted by reason in ``pipeline.drops``.

The image noise, glints and photometric factors draw from the run's own generator
(``sensor_rng(seed, "camera_render")``), so the other sensors' draws are those of the noise
model's runs. OpenCV and pupil-apriltags are needed (``pip install curvitrack[camera]``).
"""

from __future__ import annotations

import math
from collections import Counter
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from curvitrack.geometry import wrap_to_pi
from curvitrack.prediction.measurements import PoseMeasurement
from curvitrack.sim.camera_record import FrameOutcome, FrameScene
from curvitrack.sim.sensors import DeckState, sensor_rng

if TYPE_CHECKING:
    from curvitrack.sim.camera_render import DeckRenderer
    from curvitrack.sim.chase_config import ChaseConfig
    from curvitrack.sim.chase_world import ChaseWorld
    from curvitrack.sim.localisation import LocalisationError

F64 = NDArray[np.float64]


def require_camera_extra() -> None:
    """Raise :class:`~curvitrack.errors.InputError` ("pip install curvitrack[camera]") when
    OpenCV or pupil-apriltags does not import."""
    from curvitrack.errors import InputError
    from curvitrack.perception._optional import require_apriltags, require_cv2

    try:
        require_cv2()
        require_apriltags()
    except InputError as error:
        raise InputError(
            f"camera 'render' (the rendered camera in the loop) needs OpenCV and pupil-apriltags: "
            f"pip install curvitrack[camera] ({error})"
        ) from None


class RenderedAprilTag:
    """Renders and detects the AprilTag camera's frames of one chase (module docstring)."""

    def __init__(self, config: ChaseConfig, seed: int) -> None:
        require_camera_extra()
        from curvitrack.perception.detector import AprilTagDetector
        from curvitrack.perception.pipeline import MarkerPipeline
        from curvitrack.sim.camera_render import DeckRenderer

        chain = config.camera_chain
        self.renderer = DeckRenderer(chain.intrinsics, chain.mount, chain.layout, chain.render)
        detector = AprilTagDetector(chain.detector, chain.layout)
        self.pipeline = MarkerPipeline(detector, chain.intrinsics, chain.mount)
        self.rng = sensor_rng(seed, "camera_render")
        self.exposure = chain.render.exposure_time
        self.latency = chain.processing_latency

    def frame(self, world: ChaseWorld) -> tuple[PoseMeasurement | None, FrameScene, FrameOutcome]:
        """Render and detect the frame ending at the world's time: the measurement (None when
        dropped), the frame's truth at its stamp and its outcome, for the record."""
        t, e = world.t, self.exposure
        uav = world.uav
        position, rotation = uav.position, uav.rotation
        velocity, rates = uav.velocity, uav.body_rates
        deck = world.deck_truth()
        deck_velocity = _deck_velocity(world)
        image = render_exposure(self.renderer, world, deck, e, self.rng)
        stamp = t - 0.5 * e
        true_position = position - 0.5 * e * velocity
        true_rotation = rotation @ _turn(rates, -0.5 * e)
        seen_position, seen_rotation = estimated_pose(
            true_position, true_rotation, world.localisation
        )
        before = Counter(self.pipeline.drops.frames)
        measurement = self.pipeline.process(
            image, stamp, seen_position, seen_rotation, t_received=t + self.latency
        )
        middle = _deck_back(deck, deck_velocity, 0.5 * e)
        scene = FrameScene(
            t=t, stamp=stamp, uav_position=true_position, uav_rotation=true_rotation,
            deck=(float(middle.x), float(middle.y), float(middle.z),
                  float(wrap_to_pi(float(middle.heading)))),
            uav_speed=math.hypot(float(velocity[0]), float(velocity[1])),
            deck_speed=math.hypot(deck_velocity[0], deck_velocity[1]),
        )  # fmt: skip
        return measurement, scene, self._outcome(measurement, before)

    def _outcome(self, measurement: PoseMeasurement | None, before: Counter[str]) -> FrameOutcome:
        """The frame's outcome from the pipeline's last detection and its drop count."""
        detection = self.pipeline.last_detection
        error, rule, tags = math.nan, "", 0
        if detection is not None:
            chosen = detection.reprojection_error_px
            error = math.nan if chosen is None else float(chosen)
            rule = detection.decided_by or ""
            tags = len(detection.tag_ids)
        reason = ""
        if measurement is None:
            grown = self.pipeline.drops.frames - before
            reason = next(iter(grown), "non_finite")
        return FrameOutcome(measurement, reason, error, rule, tags)


def render_exposure(
    renderer: DeckRenderer,
    world: ChaseWorld,
    deck: DeckState,
    exposure: float,
    rng: np.random.Generator,
) -> NDArray[np.uint8]:
    """The mono8 frame exposed from ``world.t - exposure`` to ``world.t`` [s]: the true UAV
    pose and the deck's true state ``deck`` (``world.deck_truth()``, which the caller has) at the
    end, extrapolated back to the start by their velocities and rates (the world keeps no past
    states; over a few milliseconds the error is far below a pixel)."""
    from curvitrack.sim.camera_render import DeckPose, UavPose

    uav = world.uav
    position, rotation = uav.position, uav.rotation
    start = UavPose(position - exposure * uav.velocity, rotation @ _turn(uav.body_rates, -exposure))
    back = _deck_back(deck, _deck_velocity(world), exposure)
    return renderer.render(
        start, UavPose(position, rotation), DeckPose.from_state(back), DeckPose.from_state(deck),
        rng,
    )  # fmt: skip


def _deck_velocity(world: ChaseWorld) -> tuple[float, float, float]:
    vx, vy = world.vessel.velocity_world
    return (vx, vy, float(world.deck.vz))


def _turn(rates: F64, dt: float) -> F64:
    """The rotation (3, 3) of body rates ``rates`` (3,) [rad/s] held for ``dt`` [s]
    (Rodrigues): R(t + dt) = R(t) @ _turn(rates, dt)."""
    vector = np.asarray(rates, dtype=float) * dt
    angle = float(np.linalg.norm(vector))
    if angle < 1e-12:
        return np.eye(3)
    k = vector / angle
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * cross + (1.0 - math.cos(angle)) * (cross @ cross)


def _deck_back(deck: DeckState, velocity: tuple[float, float, float], dt: float) -> DeckState:
    """The deck's state ``dt`` [s] earlier, extrapolated by its velocity (3,) [m/s] and its
    roll, pitch and heading rates."""
    return DeckState(
        x=float(deck.x) - dt * velocity[0], y=float(deck.y) - dt * velocity[1],
        z=float(deck.z) - dt * velocity[2],
        heading=float(deck.heading) - dt * float(deck.heading_rate),
        roll=float(deck.roll) - dt * float(deck.roll_rate),
        pitch=float(deck.pitch) - dt * float(deck.pitch_rate),
    )  # fmt: skip


def estimated_pose(
    position: F64, rotation: F64, localisation: LocalisationError | None
) -> tuple[F64, F64]:
    """The UAV's pose as its state estimate has it: position + e_p, R(delta) R_wb (the
    world-frame attitude error delta; :mod:`curvitrack.sim.localisation`)."""
    if localisation is None:
        return position, rotation
    error = np.asarray(localisation.attitude, dtype=float)
    return position + localisation.position, _turn(error, 1.0) @ rotation
