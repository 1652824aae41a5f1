"""The closed loop of a chase: vessel, waves -> camera -> predictor -> mission -> MPC -> quadrotor.

One run (:func:`run_chase`) steps a common clock at the vessel's integration step (``dt``, 0.02 s
by default); on it:

- the vessel (:class:`~curvitrack.sim.world.VesselSimulator`, own autopilot rate) and the UAV
  (:class:`~curvitrack.sim.uav_simulator.UAVSimulator`: plant and MRS-like inner loop at their own
  fine steps) are advanced to the next clock time;
- the AprilTag camera takes a frame at 30 Hz (the first clock time at or after each frame time)
  from the UAV's actual camera pose (its position and attitude, camera looking down the body
  -z axis): the deck is seen only inside the field of view and range, noise grows with the
  distance, the deck's heave is in its pose; each measurement reaches the predictor after the
  sensor's latency;
- the mission and the MPC run at ``control_rate`` (20-50 Hz): the predictor's forecast over the MPC
  horizon becomes a :class:`~curvitrack.control.mission.DeckForecast`, the mission turns it into a
  reference, the MPC into a velocity and heading-rate command for the inner loop;
- contact: when the landing gear (``gear_height`` below the UAV's origin) reaches the deck surface
  inside the deck square, it is a touchdown (success within ``success_radius`` of the centre); when
  it reaches the water outside the deck it is a crash. Either ends the run.

A predictor exception or an MPC fallback is logged as a mission failure: the UAV brakes and climbs
and the run goes on. Everything random (waves, sensor noise and dropouts) is drawn from generators
seeded by ``seed``, so a run is reproducible.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, field_validator, model_validator

from curvitrack.configbase import Config
from curvitrack.control.mission import DeckForecast, LandingAttempt, LandingMission, MissionEvent
from curvitrack.control.mission_config import MissionConfig, VehicleLimits, check_feasible
from curvitrack.control.mpc import LandingMPC
from curvitrack.control.mpc_config import MPCConfig
from curvitrack.errors import InputError
from curvitrack.geometry import rotation_zyx, world_to_body_xy
from curvitrack.prediction.base import Predictor
from curvitrack.prediction.measurements import (
    SENSOR_NAMES,
    ImuMeasurement,
    Measurement,
    PoseMeasurement,
    PositionMeasurement,
)
from curvitrack.prediction.registry import METHODS, method_config
from curvitrack.prediction.registry import make_predictor as registry_predictor
from curvitrack.sim.camera import CameraPose
from curvitrack.sim.paths import SCENARIOS, Path, scenario_path, waypoints_path
from curvitrack.sim.quadrotor_config import RangefinderConfig, UAVSimConfig
from curvitrack.sim.rangefinder import Rangefinder
from curvitrack.sim.sensor_config import AprilTagConfig, GnssConfig, ImuConfig, UvdarConfig
from curvitrack.sim.sensors import AprilTagSensor, GnssSensor, ImuSensor, UvdarSensor, sensor_rng
from curvitrack.sim.sensors import DeckState as SensorDeckState
from curvitrack.sim.uav_simulator import UAVSimulator
from curvitrack.sim.vessel_presets import vessel_preset
from curvitrack.sim.waves import WaveField
from curvitrack.sim.waves import sea_state as sea_state_config
from curvitrack.sim.world import VesselSimConfig, VesselSimulator, check_speed

#: the extra scenario of the closed loop: a straight line along +x (waypoints_path, no turns).
STRAIGHT = "straight"


class ChaseConfig(Config):
    """One chase: the vessel's run, the UAV, its sensors, predictor rate, mission and MPC."""

    scenario: str = Field(
        "triangle", description=f"vessel path: one of {', '.join([*SCENARIOS, STRAIGHT])}"
    )
    straight_length: float = Field(
        2000.0, gt=0.0, description="length of the 'straight' scenario's path [m]"
    )
    vessel: str = Field("fast", description="vessel preset (curvitrack.sim.vessel_presets)")
    speed: float = Field(3.0, gt=0.0, description="vessel speed over ground [m/s]")
    sea_state: str = Field("vrx-task", description="wave setting (curvitrack.sim.waves.SEA_STATES)")
    duration: float = Field(60.0, gt=0.0, description="simulated time [s]; a contact ends earlier")
    control_rate: float = Field(
        20.0,
        ge=20.0,
        le=50.0,
        description="mission + MPC rate [Hz]; the paper's MPC runs at >= 20 Hz (DESIGN.md); the "
        "period must be a whole number of clock steps (vessel_sim.dt)",
    )
    landing_time: float | None = Field(
        None,
        ge=0.0,
        description="time [s] at which a landing is requested (the study draws it at random while "
        "following); None: follow only",
    )
    uav_start: Literal["ahead", "following"] = Field(
        "ahead",
        description="'ahead': the UAV starts hovering at the follow height uav_start_lead ahead "
        "of the deck and must acquire and catch it; 'following': it starts at the follow height "
        "above the deck centre with the deck's velocity (the paper's attempts start 'once the UAV "
        "was following'; from hover, a 5 m/s deck is lost while the UAV accelerates)",
    )
    uav_start_lead: float | None = Field(
        None,
        description="with uav_start 'ahead': the UAV starts hovering at the follow height this far "
        "ahead of the deck along its heading [m], so that the deck passes below while the UAV "
        "speeds up; None: speed^2 / (2 a_max), the distance the deck gains while the UAV "
        "accelerates at the MPC's horizontal acceleration bound to the vessel's speed",
    )
    sensors: tuple[str, ...] = Field(
        ("apriltag",),
        description="sensors simulated and fed to the predictor: 'apriltag' (always: the "
        "mission's marker) and any of 'uvdar', 'gnss', 'imu' (the paper's baselines fuse all four)",
    )
    forecast_coast_limit: float = Field(
        2.0,
        gt=0.0,
        description="the predictor's forecast goes to the mission only while the marker was seen "
        "within this time [s]; older, the mission searches around the last known deck. 2 s is the "
        "longest horizon the paper evaluates (Table I); a forecast coasting far beyond it drifts, "
        "in heave too: measured here at 5 m/s, a search centred on a 26 s old CurviTrack "
        "forecast followed its extrapolated deck height down into the water",
    )
    vessel_sim: VesselSimConfig = VesselSimConfig()
    uav: UAVSimConfig = UAVSimConfig()
    apriltag: AprilTagConfig = AprilTagConfig()
    uvdar: UvdarConfig = UvdarConfig()
    gnss: GnssConfig = GnssConfig()
    imu: ImuConfig = ImuConfig()
    rangefinder: RangefinderConfig = RangefinderConfig()
    mission: MissionConfig = MissionConfig()
    mpc: MPCConfig = Field(
        default_factory=lambda: MPCConfig(command_lookahead_steps=20, solver_time_limit_s=1.0),
        description="the landing MPC; the command is its predicted velocity 0.2 s ahead: with the "
        "default 0.05 s the simulated inner loop lags a 3 m/s deck by > 10 m (measured here, "
        "docs/mission.md), with 0.2 s it closes the gap within ~3 s. The QP time limit is 1 s "
        "instead of the vehicle's 20 ms so that a simulated run does not depend on the machine's "
        "load (a busy machine timed out solves, i.e. fallbacks, that an idle one did not); DAQP's "
        "iteration limit still bounds the work, deterministically",
    )

    @field_validator("sensors")
    @classmethod
    def _sensors(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        unknown = [name for name in value if name not in SENSOR_NAMES]
        if unknown:
            raise ValueError(f"unknown {unknown}; valid: {', '.join(SENSOR_NAMES)}")
        if "apriltag" not in value:
            raise ValueError("must include 'apriltag' (the mission's marker)")
        return tuple(dict.fromkeys(value))

    @model_validator(mode="after")
    def _clock(self) -> ChaseConfig:
        if self.scenario not in (*SCENARIOS, STRAIGHT):
            raise ValueError(
                f"scenario: unknown {self.scenario!r}; valid: {', '.join([*SCENARIOS, STRAIGHT])}"
            )
        period = 1.0 / self.control_rate
        ratio = period / self.vessel_sim.dt
        if abs(ratio - round(ratio)) > 1e-6:
            raise ValueError(
                f"control_rate: the period {period:g} s is not a whole number of clock steps "
                f"(vessel_sim.dt = {self.vessel_sim.dt:g} s)"
            )
        return self

    @property
    def control_every(self) -> int:
        """Clock steps per control tick."""
        return round(1.0 / (self.control_rate * self.vessel_sim.dt))


@dataclass(frozen=True)
class Contact:
    """The run's end by contact: ``kind`` is ``"touchdown"`` or ``"crash"`` (gear on the water).

    ``offset`` is the horizontal distance of the UAV from the deck centre [m]; ``success`` applies
    the paper's rule (within ``success_radius`` on the deck).
    """

    t: float
    kind: str
    offset: float
    success: bool


@dataclass
class ChaseResult:
    """Logs of one chase, one row per control tick (world frame ENU, SI units).

    Attributes:
        t: time [s]; uav, deck: (N, 3) UAV origin and deck-centre positions [m];
        mode: mission mode per tick; distance: horizontal UAV-deck distance [m];
        vessel_heading_rate: the vessel's yaw rate [rad/s] (to select turns);
        marker_age: time since the marker was last seen [s] (inf before the first sighting);
        solve_time: MPC wall time per tick [s].
        events, attempts: the mission's log; contact: how the run ended, None if by time.
        measurements: AprilTag detections; frames: camera frames taken.
        wall_time: wall-clock time of the run [s]; real_time_factor: simulated / wall time.
    """

    predictor: str
    seed: int
    t: NDArray[np.float64]
    uav: NDArray[np.float64]
    deck: NDArray[np.float64]
    mode: list[str]
    distance: NDArray[np.float64]
    vessel_heading_rate: NDArray[np.float64]
    marker_age: NDArray[np.float64]
    solve_time: NDArray[np.float64]
    events: list[MissionEvent]
    attempts: list[LandingAttempt]
    contact: Contact | None
    measurements: int
    frames: int
    wall_time: float
    real_time_factor: float
    failures: list[str] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.contact is not None and self.contact.success

    @property
    def crashed(self) -> bool:
        return self.contact is not None and self.contact.kind == "crash"


def make_predictor(name: str, sensors: tuple[str, ...] = ("apriltag",)) -> Predictor:
    """A fresh predictor by name (:data:`curvitrack.prediction.registry.METHODS`, default
    config) fusing ``sensors``; :class:`InputError` listing the valid names otherwise, or when
    the method cannot fuse a sensor (CurviTrack takes pose sensors only)."""
    if name not in METHODS:
        raise InputError(f"unknown predictor {name!r}; valid predictors: {', '.join(METHODS)}")
    return registry_predictor(name, method_config(name, sensors=sensors))


class _Schedule:
    """A sensor's sample times on the clock: the first clock time at or after each k / rate."""

    def __init__(self, rate: float) -> None:
        self.period = 1.0 / rate
        self.next = 0.0

    def due(self, t: float) -> bool:
        if t < self.next - 1e-9:
            return False
        self.next += self.period * max(1, math.floor((t - self.next) / self.period + 1e-9) + 1)
        return True


def check_chase(config: ChaseConfig) -> None:
    """Raise :class:`InputError` for a chase the vehicles cannot fly, before anything runs.

    Checks: the vessel preset can hold ``speed`` on paths; the UAV's horizontal speed bound
    (the MPC constraint set) exceeds the vessel's speed, else it cannot keep up; the mission is
    feasible for the UAV and its camera (:func:`check_feasible`: speeds, the marker in the camera's
    range from the follow and search heights, the gate offset in the footprint); the mission's
    deck size is the vessel's deck.
    """
    params = vessel_preset(config.vessel)
    check_speed(params, config.speed, config.vessel_sim)
    bound = config.mpc.constraints.horizontal.speed
    if config.speed >= bound:
        raise InputError(
            f"speed: the vessel's {config.speed:g} m/s is not below the UAV's horizontal speed "
            f"bound {bound:g} m/s (mpc.constraints); the UAV could not catch up"
        )
    check_feasible(config.mission, vehicle_limits(config))
    m = config.mission
    if not (params.deck_length == params.deck_width == m.deck_size):
        raise InputError(
            f"mission.deck_size {m.deck_size} m must match the deck of vessel {params.name!r} "
            f"({params.deck_length} m x {params.deck_width} m)"
        )


def vehicle_limits(config: ChaseConfig) -> VehicleLimits:
    """What the simulated UAV can do, from the MPC's constraint set and the AprilTag camera."""
    limits = config.mpc.constraints
    camera = config.apriltag.camera
    velocity_gain = config.uav.controller.kv_z
    if velocity_gain <= 0.0:
        raise InputError(
            "uav.controller.kv_z must be > 0: without a vertical velocity gain the UAV cannot "
            "stop a descent"
        )
    return VehicleLimits(
        max_horizontal_speed=limits.horizontal.speed,
        max_horizontal_acceleration=limits.horizontal.acceleration,
        max_vertical_speed=limits.vertical.speed,
        max_vertical_acceleration=limits.vertical.acceleration,
        camera_fov_x_deg=camera.fov_wide_deg,
        camera_fov_y_deg=camera.fov_narrow_deg,
        camera_range=camera.max_range,
        camera_height=config.mission.gear_height,  # the camera sits at the UAV's origin
        vertical_response_time=1.0 / velocity_gain,
    )


def _path(config: ChaseConfig) -> Path:
    if config.scenario == STRAIGHT:
        return waypoints_path(
            [[0.0, 0.0], [config.straight_length, 0.0]],
            turn_radius=1.0,
            spacing=config.vessel_sim.geometry.spacing,
        )
    return scenario_path(config.scenario, config.vessel_sim.geometry)


def _forecast(predictor: Predictor, times: NDArray[np.float64]) -> DeckForecast:
    prediction = predictor.predict_at(times)
    pose, velocity = prediction.pose, prediction.velocity
    return DeckForecast(
        t=times,
        x=pose[:, 0],
        y=pose[:, 1],
        z=pose[:, 2],
        vx=velocity[:, 0],
        vy=velocity[:, 1],
        vz=velocity[:, 2],
        heading=pose[:, 3],
        heading_rate=velocity[:, 3],
    )


def run_chase(config: ChaseConfig, predictor_name: str, seed: int) -> ChaseResult:
    """Run one chase (module docstring) with the predictor ``predictor_name`` and ``seed``.

    Raises:
        InputError: unknown predictor, vessel, sea state; a seed that is not a non-negative
            integer; a mission the vehicle cannot fly (before the run starts).
    """
    wall_start = time.perf_counter()
    check_chase(config)
    predictor = make_predictor(predictor_name, config.sensors)
    sensor = AprilTagSensor(config.apriltag, sensor_rng(seed, "apriltag"))
    uvdar = UvdarSensor(config.uvdar, sensor_rng(seed, "uvdar"))
    gnss = GnssSensor(config.gnss, sensor_rng(seed, "gnss"))
    imu = ImuSensor(config.imu, sensor_rng(seed, "imu"))
    waves = WaveField(sea_state_config(config.sea_state), int(seed))
    vessel = VesselSimulator(
        vessel_preset(config.vessel), _path(config), config.speed, waves, config.vessel_sim
    )
    mpc = LandingMPC(config.mpc)
    mission = LandingMission(
        config.mission, vehicle_limits(config), config.mpc.dt_p, config.mpc.prediction_horizon
    )
    if config.landing_time is not None:
        mission.schedule_landing(config.landing_time)
    m = config.mission
    deck0 = vessel.deck()
    s0 = vessel.state
    if config.uav_start == "following":
        lead, start_velocity = 0.0, (*vessel.velocity_world, 0.0)
    else:
        lead, start_velocity = config.uav_start_lead, (0.0, 0.0, 0.0)
        if lead is None:
            lead = config.speed**2 / (2.0 * config.mpc.constraints.horizontal.acceleration)
    start = (
        s0.x + lead * math.cos(s0.heading),
        s0.y + lead * math.sin(s0.heading),
        deck0.z + m.gear_height + m.follow_height,
    )
    uav = UAVSimulator(config.uav, config.mpc.constraints, start, vessel.heading, start_velocity)
    rangefinder = Rangefinder(config.rangefinder, sensor_rng(seed, "rangefinder"))
    params = vessel.vessel

    dt = config.vessel_sim.dt
    steps = round(config.duration / dt)
    control_every = config.control_every
    frame_clock = _Schedule(config.apriltag.rate)
    extra = {
        name: _Schedule(getattr(config, name).rate) for name in config.sensors if name != "apriltag"
    }
    tau = config.mpc.dt_p * np.arange(1, config.mpc.prediction_horizon + 1)
    half_deck = m.deck_size / 2.0
    deck_size = (params.deck_length, params.deck_width)

    in_flight: list[tuple[float, int, Measurement]] = []  # heap by arrival time
    sent = 0
    seen_at: float | None = None
    frames = detections = 0
    failures: list[str] = []
    log_t, log_uav, log_deck, log_mode, log_rate, log_age, log_solve = [], [], [], [], [], [], []
    contact: Contact | None = None

    max_elevation = float(np.sum(np.abs(waves.amplitude)))
    deck = previous_deck = vessel.deck()
    for k in range(steps + 1):
        t = k * dt
        vs = vessel.state
        frame = frame_clock.due(t)
        control = k % control_every == 0
        if frame or control or extra:
            quad = uav.state
        if frame:
            frames += 1
            measured = _pose(sensor, t, vs, vessel.heading, deck, quad)
            if measured is not None:
                detections += 1
                heapq.heappush(in_flight, (measured.t_received, sent, measured))
                sent += 1
        for name, schedule in extra.items():
            if schedule.due(t):
                for measured in _extra_measurements(
                    name, uvdar, gnss, imu, t, vs, vessel.heading, deck, previous_deck, dt, quad
                ):
                    heapq.heappush(in_flight, (measured.t_received, sent, measured))
                    sent += 1
        while in_flight and in_flight[0][0] <= t + 1e-9:
            measurement = heapq.heappop(in_flight)[2]
            try:
                predictor.update(measurement)
                if measurement.sensor == "apriltag":
                    seen_at = measurement.t
            except Exception as error:
                failures.append(f"{t:.2f} predictor update: {error}")
                mission.report_failure(t, "predictor", str(error))
        if control:
            state = uav.mpc_state()
            forecast = None
            fresh = seen_at is not None and t - seen_at <= config.forecast_coast_limit
            if predictor.initialised and fresh:
                try:
                    forecast = _forecast(predictor, t + tau)
                except Exception as error:
                    failures.append(f"{t:.2f} predictor forecast: {error}")
                    mission.report_failure(t, "predictor", str(error))
            height = _gear_height(rangefinder, quad, vs, deck, waves, t, deck_size, m.gear_height)
            out = mission.step(t, state, forecast, seen_at, height)
            result = mpc.solve(state, out.reference, out.deck_z, out.deck_vz)
            if result.is_fallback:
                failures.append(f"{t:.2f} mpc: {result.status}")
                mission.report_failure(t, "mpc", result.status)
                velocity, heading_rate = mission.brake_command()
            else:
                velocity, heading_rate = result.velocity_command, result.heading_rate_command
            uav.command(t, velocity, heading_rate)
            log_t.append(t)
            log_uav.append(quad.position)
            log_deck.append((vs.x, vs.y, deck.z))
            log_mode.append(out.mode.value)
            log_rate.append(vs.yaw_rate)
            log_age.append(math.inf if seen_at is None else t - seen_at)
            log_solve.append(result.solve_time_s)
        if k == steps:
            break
        vessel.step(dt)
        uav.advance(t + dt)
        previous_deck, deck = deck, vessel.deck()
        contact = _contact(t + dt, uav, vessel, deck, waves, max_elevation, half_deck, m)
        if contact is not None:
            break

    wall = time.perf_counter() - wall_start
    uav_xyz = np.asarray(log_uav, dtype=float).reshape(-1, 3)
    deck_xyz = np.asarray(log_deck, dtype=float).reshape(-1, 3)
    simulated = contact.t if contact is not None else steps * dt
    return ChaseResult(
        predictor=predictor_name,
        seed=int(seed),
        t=np.asarray(log_t),
        uav=uav_xyz,
        deck=deck_xyz,
        mode=log_mode,
        distance=np.hypot(*(uav_xyz[:, :2] - deck_xyz[:, :2]).T),
        vessel_heading_rate=np.asarray(log_rate),
        marker_age=np.asarray(log_age),
        solve_time=np.asarray(log_solve),
        events=list(mission.events),
        attempts=list(mission.attempts),
        contact=contact,
        measurements=detections,
        frames=frames,
        wall_time=wall,
        real_time_factor=simulated / wall if wall > 0 else math.inf,
        failures=failures,
    )


def _pose(sensor, t, vs, heading, deck, quad) -> PoseMeasurement | None:
    """A pose sensor's measurement of the deck from the UAV's camera, as the predictor takes it."""
    measured = sensor.measure(
        t,
        SensorDeckState(vs.x, vs.y, deck.z, heading, deck.roll, deck.pitch),
        CameraPose(position=quad.position, rotation=quad.rotation),
    )
    if measured is None:
        return None
    return PoseMeasurement(
        measured.t,
        measured.x,
        measured.y,
        measured.z,
        measured.heading,
        sensor=sensor.name,
        t_received=measured.t_received,
    )


def _extra_measurements(name, uvdar, gnss, imu, t, vs, heading, deck, previous_deck, dt, quad):
    """The baselines' extra sensors at time ``t``: UVDAR pose (from the UAV's camera), GNSS
    position and IMU attitude and rates of the vessel (communicated, with latency). The deck's
    roll and pitch rates are differences over the last clock step ``dt``."""
    if name == "uvdar":
        measured = _pose(uvdar, t, vs, heading, deck, quad)
        return [] if measured is None else [measured]
    if name == "gnss":
        fix = gnss.measure(t, SensorDeckState(vs.x, vs.y, deck.z, heading))
        return [PositionMeasurement(t, fix["x"], fix["y"], fix["z"], "gnss", fix["t_received"])]
    state = SensorDeckState(
        vs.x,
        vs.y,
        deck.z,
        heading,
        deck.roll,
        deck.pitch,
        roll_rate=(deck.roll - previous_deck.roll) / dt,
        pitch_rate=(deck.pitch - previous_deck.pitch) / dt,
        heading_rate=vs.yaw_rate,
    )
    sample = imu.measure(t, state)
    values = [sample[n] for n in ("roll", "pitch", "heading", "roll_rate", "pitch_rate")]
    return [ImuMeasurement(t, *values, sample["heading_rate"], "imu", sample["t_received"])]


def _gear_height(rangefinder, quad, vs, deck, waves, t, deck_size, gear_height) -> float | None:
    """The rangefinder reading as the mission takes it: gear height above the surface [m]."""
    position, rotation = quad.position, quad.rotation
    reading = rangefinder.measure(
        position,
        rotation,
        float(waves.elevation(t, position[0], position[1])),
        (vs.x, vs.y, deck.z),
        rotation_zyx(deck.roll, deck.pitch, vs.heading),
        deck_size,
    )
    if reading is None:
        return None
    mount_z = float(rotation[2] @ rangefinder.config.mount_offset)
    return max(0.0, reading.range * float(rotation[2, 2]) + mount_z - gear_height)


def _contact(
    t, uav, vessel, deck, waves, max_elevation, half_deck, mission: MissionConfig
) -> Contact | None:
    """Touchdown on the deck square or crash on the water, from the true states (None: airborne).

    The water's elevation is evaluated only when the gear is below the highest possible wave
    crest (``max_elevation``, the sum of the wave amplitudes) [m].
    """
    position = uav.quadrotor.flat_state()[0]
    gear_z = position[2] - mission.gear_height
    s = vessel.state
    dx, dy = position[0] - s.x, position[1] - s.y
    bx, by = world_to_body_xy(s.heading, dx, dy)
    on_deck = abs(bx) <= half_deck and abs(by) <= half_deck
    offset = math.hypot(dx, dy)
    if on_deck:
        if gear_z <= deck.z:
            return Contact(t, "touchdown", offset, mission.is_success(offset, 0.0))
        return None
    if gear_z <= float(waves.elevation(t, position[0], position[1])):
        return Contact(t, "crash", offset, False)
    return None
