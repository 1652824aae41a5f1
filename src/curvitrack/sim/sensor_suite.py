"""The UAV's simulated sensors in a chase (:class:`SensorSuite`).

On the chase's clock each sensor samples at its rate (the first clock time at or after each
k / rate, :class:`Schedule`):

- the AprilTag camera (30 Hz) from the UAV's actual camera pose (its position and attitude, the
  camera looking down the body -z axis): the deck is seen only inside the field of view and range,
  noise grows with the distance, the deck's heave is in its pose; with
  ``ChaseConfig.localisation`` on, the world-frame pose is seen through the UAV's state estimate;
  with ``ChaseConfig.camera = "render"`` each frame is rendered and detected instead
  (:mod:`curvitrack.sim.rendered_apriltag`); every frame is a row of the suite's
  ``camera_record`` (:mod:`curvitrack.sim.camera_record`);
- optionally UVDAR (pose, from the same camera pose), the vessel's GNSS and IMU (communicated);
- the downward rangefinder, read at the control rate: the landing gear's height above the
  surface below.

Every measurement travels to the autopilot with its sensor's latency (a heap ordered by arrival
time); :meth:`SensorSuite.poll` returns those that have arrived by the clock time, as
:mod:`curvitrack.prediction.measurements` types. Each sensor draws from its own seeded generator
(:func:`~curvitrack.sim.sensors.sensor_rng`).
"""

from __future__ import annotations

import dataclasses
import heapq
import math

import numpy as np
from numpy.typing import NDArray

from curvitrack.errors import InputError
from curvitrack.prediction.measurements import (
    ImuMeasurement,
    PoseMeasurement,
    PositionMeasurement,
    RangefinderMeasurement,
    arrival_time,
)
from curvitrack.sim.camera import CameraPose
from curvitrack.sim.camera_record import CameraRecorder, FrameOutcome, model_frame
from curvitrack.sim.chase_config import ChaseConfig
from curvitrack.sim.chase_world import ChaseWorld
from curvitrack.sim.localisation import LocalisationError
from curvitrack.sim.rangefinder import DeckPlate, Rangefinder
from curvitrack.sim.rendered_apriltag import RenderedAprilTag
from curvitrack.sim.sensor_models import AprilTagSensor, GnssSensor, ImuSensor, UvdarSensor
from curvitrack.sim.sensors import sensor_rng

SuiteMeasurement = PoseMeasurement | PositionMeasurement | ImuMeasurement | RangefinderMeasurement
#: tolerance on clock comparisons [s]
_TIME_EPS = 1e-9


class Schedule:
    """A sensor's sample times on the clock: the first clock time at or after each k / rate."""

    def __init__(self, rate: float) -> None:
        self.period = 1.0 / rate
        self.next = 0.0

    def due(self, t: float) -> bool:
        """Whether a sample is due at clock time ``t`` [s] (then the next one is scheduled)."""
        if t < self.next - _TIME_EPS:
            return False
        self.next += self.period * max(1, math.floor((t - self.next) / self.period + 1e-9) + 1)
        return True


class SensorSuite:
    """AprilTag camera, the configured extra deck sensors and the rangefinder of one chase.

    Args:
        config: the chase (sensor configs, ``sensors``, ``control_rate``).
        seed: the run's seed; each sensor's generator is derived from it and its name.

    Attributes:
        frames: camera frames taken; detections: AprilTag detections among them.
        camera_record: one row per camera frame
            (:class:`~curvitrack.sim.camera_record.CameraRecorder`; ``frames()`` the record).
    """

    def __init__(self, config: ChaseConfig, seed: int) -> None:
        self.config = config
        suite = config.sensor_suite
        self.apriltag = AprilTagSensor(suite.apriltag, sensor_rng(seed, "apriltag"))
        self.uvdar = UvdarSensor(suite.uvdar, sensor_rng(seed, "uvdar"))
        self.gnss = GnssSensor(suite.gnss, sensor_rng(seed, "gnss"))
        self.imu = ImuSensor(suite.imu, sensor_rng(seed, "imu"))
        self.rangefinder = Rangefinder(config.rangefinder, sensor_rng(seed, "rangefinder"))
        self._camera = Schedule(suite.apriltag.rate)
        self._extra = {
            name: Schedule(getattr(suite, name).rate)
            for name in config.sensors
            if name != "apriltag"
        }
        self._range = Schedule(config.control_rate)
        self._in_flight: list[tuple[float, int, SuiteMeasurement]] = []
        self._sent = 0
        self.frames = self.detections = 0
        self.camera_record = CameraRecorder(config)
        #: the rendered camera (``camera = "render"``), None for the noise model
        self.rendered = RenderedAprilTag(config, seed) if config.camera == "render" else None

    def poll(self, world: ChaseWorld) -> list[SuiteMeasurement]:
        """Take the samples due at the world's time; return what has arrived by then, in
        arrival order."""
        t = world.t
        camera = None  # the UAV's camera pose, read once and only when a sample is due
        if self._camera.due(t):
            self.frames += 1
            camera = world.camera_pose()
            pose = self._marker_frame(world, camera)
            if pose is not None:
                self.detections += 1
                self._send(pose)
        for name, schedule in self._extra.items():
            if schedule.due(t):
                camera = world.camera_pose() if camera is None else camera
                measured = self._extra_measurement(name, world, camera)
                if measured is not None:
                    self._send(measured)
        if self._range.due(t):
            height = self._gear_height(world, world.camera_pose() if camera is None else camera)
            if height is not None:
                self._send(RangefinderMeasurement(t, height, t_received=t))
        arrived = []
        while self._in_flight and self._in_flight[0][0] <= t + _TIME_EPS:
            arrived.append(heapq.heappop(self._in_flight)[2])
        return arrived

    def _marker_frame(self, world: ChaseWorld, camera: CameraPose) -> PoseMeasurement | None:
        """One AprilTag camera frame, rendered or from the noise model (the model's pose seen
        through the UAV's state estimate), recorded; its measurement or None."""
        if self.rendered is not None:
            pose, scene, outcome = self.rendered.frame(world)
            self.camera_record.add(scene, outcome)
            return pose
        deck = world.deck_truth()
        pose = self.apriltag.measure(world.t, deck, camera)
        if pose is not None and world.localisation is not None:
            pose = _through_estimate(pose, world.localisation, camera.position)
        self.camera_record.add(model_frame(world, deck, camera), FrameOutcome(pose))
        return pose

    def _send(self, measurement: SuiteMeasurement) -> None:
        heapq.heappush(self._in_flight, (arrival_time(measurement), self._sent, measurement))
        self._sent += 1

    def _extra_measurement(self, name: str, world: ChaseWorld, camera: CameraPose):
        """The baselines' extra sensors: UVDAR pose (from the UAV's camera), the vessel's GNSS
        position and IMU attitude and rates (communicated, with latency)."""
        if name == "uvdar":
            pose = self.uvdar.measure(world.t, world.deck_truth(), camera)
            if pose is not None and world.localisation is not None:
                pose = _through_estimate(pose, world.localisation, camera.position)
            return pose
        sensor = self.gnss if name == "gnss" else self.imu
        return sensor.measure(world.t, world.deck_truth())

    def _gear_height(self, world: ChaseWorld, uav: CameraPose) -> float | None:
        """The rangefinder's reading as the gear's height above the surface below [m]: the range
        times the cosine of the tilt, plus the mount's height, minus the gear height. ``uav``
        is the UAV's pose with its rotation (:meth:`ChaseWorld.camera_pose`)."""
        position, rotation = uav.position, uav.rotation
        if rotation is None:
            raise InputError("the rangefinder needs the UAV's rotation, not only its heading")
        deck_centre, deck_rotation = world.deck_pose()
        reading = self.rangefinder.measure(
            position,
            rotation,
            world.water_elevation(position[0], position[1]),
            DeckPlate(deck_centre, world.deck_size, deck_rotation),
        )
        if reading is None:
            return None
        mount_z = float(rotation[2] @ self.rangefinder.config.mount_offset)
        gear = self.config.mission.gear_height
        return max(0.0, reading.range * float(rotation[2, 2]) + mount_z - gear)


def _through_estimate(
    pose: PoseMeasurement, localisation: LocalisationError, uav_position: NDArray[np.float64]
) -> PoseMeasurement:
    """A camera's marker pose as the UAV puts it into the world frame with its state estimate
    (:meth:`~curvitrack.sim.localisation.LocalisationError.seen`)."""
    position, heading = localisation.seen((pose.x, pose.y, pose.z), pose.heading, uav_position)
    x, y, z = position.tolist()
    return dataclasses.replace(pose, x=x, y=y, z=z, heading=heading)
