"""The settings of one simulated chase (:class:`ChaseConfig`) and their checks.

:class:`ChaseConfig` derives from the autopilot's shared settings
(:class:`~curvitrack.control.autopilot_config.AutopilotSettings`: sensors, heave predictor,
forecast ageing, mission, MPC) and adds the simulated world: the vessel's run, the waves, the UAV
and its sensors (the UAV's vehicle interface: :mod:`curvitrack.sim.vehicle_config`; its odometry:
:mod:`curvitrack.sim.odometry`). :func:`check_chase` rejects a chase the vehicles cannot fly
before anything runs; :func:`vehicle_limits` derives what the mission must know of the simulated
UAV and camera.
"""

from __future__ import annotations

from typing import Literal, NamedTuple

from pydantic import Field, model_validator

from curvitrack.configbase import build_config
from curvitrack.control.autopilot_config import (
    AutopilotConfig,
    AutopilotSettings,
    TrackingConfig,
)
from curvitrack.control.mission_config import VehicleLimits, check_feasible
from curvitrack.control.mpc_config import MPCConfig
from curvitrack.errors import InputError
from curvitrack.sim.camera_chain_config import CameraChainConfig, CameraMode
from curvitrack.sim.localisation import LocalisationErrorConfig
from curvitrack.sim.odometry import OdometryConfig
from curvitrack.sim.paths import Path, waypoints_path
from curvitrack.sim.quadrotor_config import RangefinderConfig, UAVSimConfig
from curvitrack.sim.real_world import REAL_WORLD_SCENARIOS, check_real_world_speed
from curvitrack.sim.real_world_config import RealWorldConfig
from curvitrack.sim.rotorpy_config import RotorpyConfig
from curvitrack.sim.scenarios import SCENARIOS, scenario_path
from curvitrack.sim.sensor_config import SensorSuiteConfig
from curvitrack.sim.vehicle_config import (
    MrsInterfaceConfig,
    Px4VelocityConfig,
    VehicleInterface,
    VelocityLagConfig,
)
from curvitrack.sim.vessel_presets import VESSEL_PRESETS, vessel_preset
from curvitrack.sim.world import VesselSimConfig, check_duration, check_speed

#: the extra scenario of the closed loop: a straight line along +x (waypoints_path, no turns).
STRAIGHT = "straight"


class ChaseConfig(AutopilotSettings):
    """One chase: the vessel's run, the UAV, its sensors, and the autopilot's settings."""

    scenario: str = Field(
        "triangle",
        description=f"vessel path: one of {', '.join([*SCENARIOS, STRAIGHT])}; or a real-world "
        "preset (land-board, towed-dinghy, usv-5m: curvitrack.sim.real_world), which fixes the "
        "body carrying the deck (vessel is then not used)",
    )
    straight_length: float = Field(
        2000.0, gt=0.0, description="length of the 'straight' scenario's path [m]"
    )
    vessel: str = Field("fast", description="vessel preset (curvitrack.sim.vessel_presets)")
    speed: float = Field(3.0, gt=0.0, description="vessel speed over ground [m/s]")
    sea_state: str = Field("vrx-task", description="wave setting (curvitrack.sim.waves.SEA_STATES)")
    localisation: LocalisationErrorConfig = Field(
        default_factory=LocalisationErrorConfig,
        description="the UAV state estimate's error: the mission and MPC act on the estimate, the "
        "camera's marker poses are put into the world frame through it (off by default)",
    )
    duration: float = Field(60.0, gt=0.0, description="simulated time [s]; a contact ends earlier")
    control_rate: float = Field(
        20.0,
        ge=20.0,
        le=50.0,
        description="autopilot (mission + MPC) rate [Hz]; the paper's MPC runs at >= 20 Hz "
        "(docs/mpc.md); the period must be a whole number of clock steps (vessel_sim.dt)",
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
    vessel_sim: VesselSimConfig = VesselSimConfig()
    uav: UAVSimConfig = UAVSimConfig()
    vehicle_interface: VehicleInterface = Field(
        "mrs",
        description="the simulated UAV (docs/simulator.md, 'Vehicle interfaces'): 'mrs', the "
        "plant under the MRS-like inner loop (uav; the paper's); 'velocity-lag', a kinematic "
        "UAV whose velocity follows the command through a first-order lag behind a delay "
        "(velocity_lag); 'px4-velocity', the plant under a PX4-style velocity controller with "
        "PX4's default parameters (px4_velocity, and uav for the plant and attitude loop); "
        "'rotorpy', rotorpy's plant and SE(3) controller with uav's numbers, flying the "
        "integrated velocity command or the plan's full state (rotorpy, rotorpy.reference; "
        "needs curvitrack[crosscheck])",
    )
    mrs: MrsInterfaceConfig = MrsInterfaceConfig()
    velocity_lag: VelocityLagConfig = VelocityLagConfig()
    px4_velocity: Px4VelocityConfig = Px4VelocityConfig()
    rotorpy: RotorpyConfig = RotorpyConfig()
    response_time_scale: float = Field(
        1.0,
        gt=0.0,
        description="the autopilot is told the vehicle's true response times (vehicle_limits) "
        "times this factor [-]: 1 a right model, e.g. 0.5 or 1.5 a wrong one",
    )
    odometry: OdometryConfig = Field(
        default_factory=OdometryConfig,
        description="what the UAV's odometry adds after the localisation error: white noise on "
        "position and velocity, acceleration reported or not (off by default)",
    )
    sensor_suite: SensorSuiteConfig = Field(
        default_factory=SensorSuiteConfig,
        description="the deck's sensors (apriltag, uvdar, gnss, imu: rates, latencies, noise, "
        "the camera's field of view; docs/sensors.md); the autopilot fuses those in sensors",
    )
    rangefinder: RangefinderConfig = RangefinderConfig()
    camera: CameraMode = Field(
        "model",
        description="the AprilTag camera: 'model', the noise model (sensor_suite.apriltag: "
        "field of view, range, noise growing with the distance; docs/sensors.md); 'render', "
        "each frame rendered (camera_chain.render) and detected by the AprilTagDetector "
        "(camera_chain; needs curvitrack[camera]); sensor_suite.apriltag.rate is the frame rate "
        "in both (docs/simulator.md, 'The rendered camera in the loop')",
    )
    camera_chain: CameraChainConfig = Field(
        default_factory=CameraChainConfig,
        description="the rendered camera's intrinsics, mount, marker layout, renderer, detector "
        "and processing latency (used with camera 'render'; the per-frame record projects the "
        "deck into its image in both modes)",
    )
    mpc: MPCConfig = Field(
        default_factory=lambda: MPCConfig(solver_time_limit_s=1.0),
        description="the landing MPC of the simulated UAV: a 1 s QP time limit instead of the "
        "vehicle's 20 ms, so that a run does not depend on the machine's load (why: "
        "docs/mission.md, parameter table)",
    )
    tracking: TrackingConfig | None = Field(  # type: ignore[assignment]
        None,
        description="how the plan becomes the vehicle's command (docs/mission.md, 'Vehicle "
        "interfaces'); None: by the vehicle interface: 'mrs' the paper's loop (start "
        "'measured': its tracker flies the plan itself, as the paper flies MRS), the others "
        "the default (start 'plan', told the vehicle's response)",
    )

    @model_validator(mode="after")
    def _clock(self) -> ChaseConfig:
        valid = (*SCENARIOS, STRAIGHT, *REAL_WORLD_SCENARIOS)
        if self.scenario not in valid:
            raise ValueError(f"scenario: unknown {self.scenario!r}; valid: {', '.join(valid)}")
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

    def autopilot_config(self, predictor: str) -> AutopilotConfig:
        """The autopilot of this chase with the USV predictor ``predictor`` (InputError naming
        the valid predictors for an unknown one)."""
        values = {name: getattr(self, name) for name in AutopilotSettings.model_fields}
        values.update(predictor=predictor, vehicle=vehicle_limits(self))
        if self.tracking is None:
            paper = self.vehicle_interface == "mrs"
            values["tracking"] = TrackingConfig(start="measured" if paper else "plan")
        return build_config(AutopilotConfig, values, source="autopilot")


def check_chase(config: ChaseConfig) -> None:
    """Raise :class:`InputError` for a chase the vehicles cannot fly, before anything runs.

    Checks: the duration is at most the longest run (``vessel_sim.max_duration``); the vessel
    preset can hold ``speed`` on paths; the UAV's horizontal speed bound
    (the MPC constraint set) exceeds the vessel's speed, else it cannot keep up; the mission is
    feasible for the UAV and its camera (:func:`check_feasible`: speeds, the marker in the camera's
    range from the follow and search heights, the gate offset in the footprint); the mission's
    deck size is the vessel's deck.
    """
    check_duration(config.duration, config.vessel_sim)
    if config.scenario in REAL_WORLD_SCENARIOS:
        real = RealWorldConfig(vessel_sim=config.vessel_sim)
        check_real_world_speed(config.scenario, config.speed, real)
        body = REAL_WORLD_SCENARIOS[config.scenario][1]
        params = vessel_preset(body if body in VESSEL_PRESETS else config.vessel)
    else:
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
    """What the simulated UAV can do, from the MPC's constraint set (and, for ``px4-velocity``,
    PX4's velocity setpoint limits), the AprilTag camera and the vehicle interface's response
    (:func:`vehicle_response`), the response times scaled by ``response_time_scale``."""
    limits = config.mpc.constraints
    camera = config.sensor_suite.apriltag.camera
    horizontal_speed, vertical_speed = limits.horizontal.speed, limits.vertical.speed
    if config.vehicle_interface == "px4-velocity":
        px4 = config.px4_velocity
        horizontal_speed = min(horizontal_speed, px4.xy_vel_max)
        vertical_speed = min(vertical_speed, px4.z_vel_max_up, px4.z_vel_max_dn)
    horizontal, vertical, delay, vertical_delay = vehicle_response(config)
    scale = config.response_time_scale
    return VehicleLimits(
        max_horizontal_speed=horizontal_speed,
        max_horizontal_acceleration=limits.horizontal.acceleration,
        max_vertical_speed=vertical_speed,
        max_vertical_acceleration=limits.vertical.acceleration,
        camera_fov_x_deg=camera.fov_wide_deg,
        camera_fov_y_deg=camera.fov_narrow_deg,
        camera_range=camera.max_range,
        camera_height=config.mission.gear_height,  # the camera sits at the UAV's origin
        vertical_response_time=scale * vertical,
        horizontal_response_time=scale * horizontal,
        command_delay=delay,
        vertical_command_delay=vertical_delay,
    )


class VehicleResponse(NamedTuple):
    """A vehicle's response as the autopilot is told it: first-order lags [s] behind delays
    [s] (``vertical_delay`` None: ``delay``)."""

    horizontal: float
    vertical: float
    delay: float
    vertical_delay: float | None = None


def vehicle_response(config: ChaseConfig) -> VehicleResponse:
    """The true (horizontal response time [s], vertical response time [s], command delay [s])
    of ``config``'s vehicle interface, as first-order lags behind a delay
    (docs/simulator.md, "Vehicle interfaces"):

    * ``mrs``: horizontal ``mrs.horizontal_response_time`` (the tracker's equivalent lag,
      measured by a step test), vertical 1 / ``uav.controller.kv_z``, no delay;
    * ``velocity-lag``: its time constants and delay;
    * ``px4-velocity``: ``px4_velocity``'s response times and delays (by default its loops'
      equivalent delay-free lags, measured by a step test);
    * ``rotorpy``: with ``rotorpy.reference`` "velocity", ``rotorpy``'s response times and
      delay (a fit of its step test: docs/simulator.md, "Cross-check on rotorpy"); with
      "full-state", horizontal 0 (it tracks the plan's full state, acceleration included),
      vertical 1 / ``uav.controller.kv_z`` (its vertical velocity gain), no delay.

    Raises:
        InputError: ``mrs`` or ``rotorpy`` with ``uav.controller.kv_z`` 0 (no vertical velocity
            feedback).
    """
    interface = config.vehicle_interface
    if interface == "velocity-lag":
        lag = config.velocity_lag
        return VehicleResponse(lag.horizontal_time_constant, lag.vertical_time_constant, lag.delay)
    if interface == "px4-velocity":
        px4 = config.px4_velocity
        return VehicleResponse(
            px4.horizontal_response_time, px4.vertical_response_time, px4.command_delay,
            px4.vertical_command_delay,
        )  # fmt: skip
    velocity_gain = config.uav.controller.kv_z
    if velocity_gain <= 0.0:
        raise InputError(
            "uav.controller.kv_z must be > 0: without a vertical velocity gain the UAV cannot "
            "stop a descent"
        )
    if interface == "rotorpy":
        rotorpy = config.rotorpy
        if rotorpy.reference == "velocity":
            return VehicleResponse(
                rotorpy.horizontal_response_time,
                rotorpy.vertical_response_time,
                rotorpy.command_delay,
            )
        # tracks the plan: no horizontal lag to model
        return VehicleResponse(0.0, 1.0 / velocity_gain, 0.0)
    vertical = config.mrs.vertical_response_time
    return VehicleResponse(
        config.mrs.horizontal_response_time,
        1.0 / velocity_gain if vertical is None else vertical,
        config.mrs.command_delay,
    )


def chase_path(config: ChaseConfig) -> Path:
    """The vessel's path: the scenario's, or a straight line along +x for 'straight'."""
    if config.scenario == STRAIGHT:
        return waypoints_path(
            [[0.0, 0.0], [config.straight_length, 0.0]],
            turn_radius=1.0,
            spacing=config.vessel_sim.geometry.spacing,
        )
    return scenario_path(config.scenario, config.vessel_sim.geometry)
