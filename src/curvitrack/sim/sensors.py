"""Simulated sensors of the deck: AprilTag and UVDAR pose, GNSS position, IMU (docs/sensors.md).

Two entry points share one implementation of noise and visibility
(:mod:`curvitrack.sim.sensor_models`):

- batch: :func:`simulate_sensors` samples each sensor at its rate over a
  :class:`~curvitrack.sim.trajectory.VesselTrajectory` (truth linearly interpolated,
  :class:`TruthSampler`) and returns one log per sensor;
- per measurement (closed loop): ``AprilTagSensor(config, rng).measure(t, deck, camera)`` returns
  one :class:`~curvitrack.prediction.measurements.PoseMeasurement` or None (GNSS and IMU: typed
  readings too); it calls the same vectorised ``measure_many`` with one row.

Both take the deck's state as a :class:`DeckState`. Rates and accelerations of the truth are
central differences of its angles and world velocities (numpy.gradient).

Seeds: each sensor draws from its own numpy Generator, seeded by (seed, CRC32 of its name), so
adding or removing a sensor never changes another sensor's noise.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from curvitrack.checks import first_non_finite
from curvitrack.errors import InputError
from curvitrack.geometry import wrap_to_pi
from curvitrack.io.poselog import PoseLog
from curvitrack.io.sensor_logs import SensorLog
from curvitrack.prediction.measurements import SENSOR_NAMES
from curvitrack.sim.camera import CameraPose, FollowerCamera
from curvitrack.sim.localisation import LocalisationErrorConfig, localise_pose_log
from curvitrack.sim.sensor_config import SensorSuiteConfig
from curvitrack.sim.sensor_models import (
    AprilTagSensor,
    GnssSensor,
    ImuSensor,
    PoseSensor,
    UvdarSensor,
)
from curvitrack.sim.trajectory import VesselTrajectory

#: the simulated sensor of each name of the registry (:data:`~curvitrack.prediction.
#: measurements.SENSOR_TYPES`)
_SIMULATED = {
    sensor.name: sensor for sensor in (AprilTagSensor, UvdarSensor, GnssSensor, ImuSensor)
}


@dataclass
class DeckState:
    """Deck-centre state(s) in the world frame; every field a float or an (N,) array.

    Attributes:
        x, y, z: position [m] (z = heave); roll, pitch, heading: ZYX Euler angles [rad];
        roll_rate, pitch_rate, heading_rate: their time derivatives [rad/s];
        ax, ay, az: world-frame linear acceleration [m/s^2].
    Only the pose fields matter to the pose sensors and the GNSS; the rest default to 0.
    """

    x: NDArray[np.float64] | float
    y: NDArray[np.float64] | float
    z: NDArray[np.float64] | float
    heading: NDArray[np.float64] | float
    roll: NDArray[np.float64] | float = 0.0
    pitch: NDArray[np.float64] | float = 0.0
    roll_rate: NDArray[np.float64] | float = 0.0
    pitch_rate: NDArray[np.float64] | float = 0.0
    heading_rate: NDArray[np.float64] | float = 0.0
    ax: NDArray[np.float64] | float = 0.0
    ay: NDArray[np.float64] | float = 0.0
    az: NDArray[np.float64] | float = 0.0

    def as_arrays(self, n: int) -> DeckState:
        """The state with every field an (n,) float array; non-finite values are an InputError."""
        return DeckState(*self.block(n))

    def block(self, n: int) -> NDArray[np.float64]:
        """The fields as rows of one (12, n) float array, in declaration order, checked finite.

        The closed loop calls this with one row per camera frame, so it fills and checks one
        block at once instead of one array per field.
        """
        values = [getattr(self, name) for name in _DECK_FIELDS]
        if n == 1 and all(type(value) is float for value in values):  # the closed loop's case
            block = np.array(values).reshape(len(_DECK_FIELDS), 1)
        else:
            block = np.empty((len(_DECK_FIELDS), n))
            for row, value in zip(block, values, strict=True):
                row[...] = value
        if first_non_finite(block) >= 0:
            field_index, index = np.argwhere(~np.isfinite(block))[0]
            raise InputError(
                f"deck state {_DECK_FIELDS[field_index]} is not finite at index {int(index)}"
            )
        return block

    def position(self) -> NDArray[np.float64]:
        return np.stack(np.broadcast_arrays(self.x, self.y, self.z), axis=-1)


#: DeckState's field names in declaration order.
_DECK_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(DeckState))


def sensor_rng(seed: int, name: str) -> np.random.Generator:
    """The Generator of sensor ``name`` for run ``seed`` (independent of the other sensors)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    return np.random.default_rng([int(seed), zlib.crc32(name.encode())])


class TruthSampler:
    """Deck states and camera poses of a truth trajectory at arbitrary times (linear interpolation).

    Angles are unwrapped before interpolation and wrapped after; rates and accelerations are
    central differences of the truth (numpy.gradient; zero for a single sample).
    """

    def __init__(self, truth: VesselTrajectory, camera: CameraPose) -> None:
        t = np.asarray(truth.t, dtype=float)
        if len(t) == 0:
            raise InputError("truth trajectory is empty")
        if not np.all(np.isfinite(t)) or (len(t) > 1 and not np.all(np.diff(t) > 0)):
            raise InputError("truth.t must be finite and strictly increasing")
        position = np.asarray(camera.position, dtype=float)
        if position.shape != (len(t), 3):
            raise InputError(
                f"camera track must have one pose per truth sample: position shape "
                f"{position.shape}, expected ({len(t)}, 3)"
            )

        def derivative(values: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.gradient(values, t) if len(t) > 1 else np.zeros_like(values)

        heading = np.unwrap(np.asarray(truth.heading, dtype=float))
        self.t = t
        self._deck = {
            "x": truth.x,
            "y": truth.y,
            "z": truth.z,
            "heading": heading,
            "roll": truth.roll,
            "pitch": truth.pitch,
            "roll_rate": derivative(np.asarray(truth.roll, dtype=float)),
            "pitch_rate": derivative(np.asarray(truth.pitch, dtype=float)),
            "heading_rate": truth.heading_rate,
            "ax": derivative(np.asarray(truth.vx, dtype=float)),
            "ay": derivative(np.asarray(truth.vy, dtype=float)),
            "az": derivative(np.asarray(truth.vz, dtype=float)),
        }
        for name, values in self._deck.items():
            if not np.all(np.isfinite(values)):
                raise InputError(
                    f"truth {name} is not finite at sample "
                    f"{int(np.flatnonzero(~np.isfinite(values))[0])}"
                )
        self._camera_position = position
        self._camera_yaw = np.unwrap(np.broadcast_to(np.asarray(camera.yaw, dtype=float), t.shape))

    def sample_times(self, rate: float) -> NDArray[np.float64]:
        """Times t0 + k / rate [s] within the truth's time span."""
        count = int(np.floor((self.t[-1] - self.t[0]) * rate + 1e-9)) + 1
        return self.t[0] + np.arange(count) / rate

    def deck(self, times: NDArray[np.float64]) -> DeckState:
        values = {name: np.interp(times, self.t, column) for name, column in self._deck.items()}
        values["heading"] = np.asarray(wrap_to_pi(values["heading"]))
        return DeckState(**values)

    def camera(self, times: NDArray[np.float64]) -> CameraPose:
        position = np.column_stack(
            [np.interp(times, self.t, self._camera_position[:, i]) for i in range(3)]
        )
        return CameraPose(
            position=position,
            yaw=np.asarray(wrap_to_pi(np.interp(times, self.t, self._camera_yaw))),
        )


def simulate_sensors(
    truth: VesselTrajectory,
    *,
    names: Iterable[str] = SENSOR_NAMES,
    camera: FollowerCamera | CameraPose | None = None,
    seed: int,
    config: SensorSuiteConfig | None = None,
    localisation: LocalisationErrorConfig | None = None,
) -> dict[str, PoseLog | SensorLog]:
    """Simulate the named sensors over a truth trajectory.

    Args:
        truth: vessel ground truth (world ENU).
        names: any of ``apriltag``, ``uvdar``, ``gnss``, ``imu``.
        camera: the UAV camera for the pose sensors: a :class:`FollowerCamera` (default: one with
            the :class:`FollowerCameraConfig` defaults) or a :class:`CameraPose` track with one
            pose per truth sample.
        seed: run seed; each sensor's noise depends only on (seed, sensor name).
        config: sensor configs (default :class:`SensorSuiteConfig`).
        localisation: the UAV's state-estimate error (None: exact); the camera sensors'
            world-frame poses are then seen through it (:mod:`curvitrack.sim.localisation`).

    Returns:
        name -> log: :class:`PoseLog` for the pose sensors (detected measurements only, extras
        ``t_received``, ``range``), :class:`SensorLog` for ``gnss`` and ``imu``.

    Raises:
        InputError: unknown sensor name (the message lists the valid ones), bad seed, bad truth.
    """
    wanted = list(dict.fromkeys(names if not isinstance(names, str) else [names]))
    unknown = [name for name in wanted if name not in SENSOR_NAMES]
    if unknown:
        raise InputError(
            f"unknown sensor name(s) {', '.join(map(repr, unknown))}; "
            f"valid names: {', '.join(SENSOR_NAMES)}"
        )
    config = config or SensorSuiteConfig()
    rngs = {name: sensor_rng(seed, name) for name in wanted}
    if camera is None:
        camera = FollowerCamera()
    track = camera.track(truth) if isinstance(camera, FollowerCamera) else camera
    sampler = TruthSampler(truth, track)
    logs: dict[str, PoseLog | SensorLog] = {}
    for name in wanted:
        sensor = _SIMULATED[name](getattr(config, name), rngs[name])
        times = sampler.sample_times(sensor.config.rate)
        if isinstance(sensor, PoseSensor):
            log = sensor.measure_many(times, sampler.deck(times), sampler.camera(times))
            if localisation is not None and localisation.active:
                span = (float(truth.t[0]), float(truth.t[-1]))
                camera_at = sampler.camera(log.t).position
                log = localise_pose_log(log, camera_at, localisation, seed, span)
            logs[name] = log
        else:
            logs[name] = sensor.measure_many(times, sampler.deck(times))
    return logs
