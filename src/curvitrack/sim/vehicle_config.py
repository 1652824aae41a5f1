"""Typed configs of the simulated vehicle interfaces (``ChaseConfig.vehicle_interface``).

Which UAV the chase world flies (docs/simulator.md, "Vehicle interfaces"):

* ``mrs``: the rigid-body plant under the MRS-like inner loop
  (:class:`~curvitrack.sim.uav_simulator.UAVSimulator`; its configs are ``ChaseConfig.uav``);
  :class:`MrsInterfaceConfig` holds what the autopilot is told of it.
* ``velocity-lag``: a kinematic UAV whose velocity follows the command through a first-order lag
  behind a pure delay (:class:`~curvitrack.sim.velocity_lag.VelocityLagVehicle`,
  :class:`VelocityLagConfig`).
* ``px4-velocity``: the rigid-body plant under a PX4-style multicopter velocity controller
  (:class:`~curvitrack.sim.px4_velocity.Px4VelocityVehicle`, :class:`Px4VelocityConfig`), with
  PX4's default parameters from the PX4 parameter reference
  (https://docs.px4.io/main/en/advanced_config/parameter_reference, group "Multicopter
  Position Control") and the controller described on PX4's controller diagrams page
  (https://docs.px4.io/main/en/flight_stack/controller_diagrams.html).
* ``rotorpy``: rotorpy's multirotor plant and SE(3) controller, tracking the integral of the
  velocity command as MRS does (or the plan's full state), a cross-check on a simulator that is
  not ours (:class:`~curvitrack.sim.rotorpy_vehicle.
  RotorpyVehicle`; its config :class:`~curvitrack.sim.rotorpy_config.RotorpyConfig`; needs
  ``curvitrack[crosscheck]``).

Units are SI unless a name says otherwise (``_deg``); every field gives its source.
"""

from __future__ import annotations

import math
from typing import Literal, get_args

from pydantic import Field, model_validator

from curvitrack.configbase import Config

VehicleInterface = Literal["mrs", "velocity-lag", "px4-velocity", "rotorpy"]
#: the names ``ChaseConfig.vehicle_interface`` accepts, in the order the docs list them
VEHICLE_INTERFACES: tuple[str, ...] = get_args(VehicleInterface)

#: the PX4 parameter reference, the source of every ``Px4VelocityConfig`` default
PX4_PARAMETERS = "PX4 parameter reference (docs.px4.io/main/en/advanced_config/parameter_reference)"


class MrsInterfaceConfig(Config):
    """What the autopilot is told of the ``mrs`` vehicle beyond its constraint set and gains."""

    horizontal_response_time: float = Field(
        0.31,
        gt=0.0,
        le=5.0,
        description="[s] the equivalent first-order lag of the MRS-like tracker and SE(3) loop "
        "to horizontal velocity steps (ChaseConfig.uav, the MPC's fast constraint set), "
        "measured (curvitrack.sim.step_test.measure_response_times: steps of +-1 m/s, "
        "least-squares delay-free lag; docs/simulator.md, 'Vehicle interfaces'); re-measure it "
        "after changing the tracker, the gains or the constraint set",
    )
    vertical_response_time: float | None = Field(
        None,
        gt=0.0,
        le=5.0,
        description="[s] the vertical one the autopilot is told; None: 1 / uav.controller.kv_z "
        "(the SE(3) controller's vertical velocity gain)",
    )
    command_delay: float = Field(
        0.15,
        ge=0.0,
        le=1.0,
        description="[s] the command delay the autopilot is told: identify-vehicle's fit of the "
        "step test (a lag behind a delay; the vertical axis' delay, the horizontal's is a few "
        "hundredths longer; docs/simulator.md, 'Vehicle interfaces'). In the paper's loop "
        "(tracking.start 'measured', this vehicle's default) the command is taken this much "
        "further along the plan: 0.15 s plus the 0.05 s lookahead is the 0.2 s that flies this "
        "vehicle",
    )


class VelocityLagConfig(Config):
    """The ``velocity-lag`` vehicle: per axis dv/dt = (c(t - d) - v) / tau (module docstring)."""

    horizontal_time_constant: float = Field(
        0.56,
        gt=0.0,
        le=5.0,
        description="[s] tau of x and y: 1 / MPC_XY_VEL_P_ACC = 1 / 1.8 1/s, the lag of PX4's "
        f"default horizontal velocity P gain with ideal attitude tracking ({PX4_PARAMETERS})",
    )
    vertical_time_constant: float = Field(
        0.25,
        gt=0.0,
        le=5.0,
        description="[s] tau of z: 1 / MPC_Z_VEL_P_ACC = 1 / 4.0 1/s, PX4's default vertical "
        f"velocity P gain ({PX4_PARAMETERS})",
    )
    heading_time_constant: float = Field(
        0.2,
        gt=0.0,
        le=5.0,
        description="[s] lag of the heading rate behind its command; assumed: a multirotor's "
        "attitude loop with the yaw-rate feed-forward (without it, PX4's default yaw gain "
        f"MC_YAW_P 2.8 1/s would give 1 / 2.8 = 0.36 s; {PX4_PARAMETERS})",
    )
    delay: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="[s] pure delay d: the command in force at time s is the latest issued at "
        "or before s - d (0: none; set it to test the autopilot against transport delay)",
    )


class Px4VelocityConfig(Config):
    """PX4's multicopter velocity controller over the rigid-body plant (``px4-velocity``).

    Acceleration setpoint per axis a_sp = K_P e_v + K_I int(e_v) - K_D dv/dt, then the
    acceleration-to-thrust mapping with the tilt and thrust limits (docs/simulator.md,
    "Vehicle interfaces"). Defaults: the PX4 parameter reference, named per field.
    """

    xy_vel_p_acc: float = Field(
        1.8,
        gt=0.0,
        description="[1/s] MPC_XY_VEL_P_ACC, horizontal velocity P gain: corrective acceleration "
        f"[m/s^2] per m/s of velocity error; default 1.8 ({PX4_PARAMETERS})",
    )
    xy_vel_i_acc: float = Field(
        0.4,
        ge=0.0,
        description=f"[1/s^2] MPC_XY_VEL_I_ACC, horizontal velocity I gain; default 0.4 "
        f"({PX4_PARAMETERS})",
    )
    xy_vel_d_acc: float = Field(
        0.2,
        ge=0.0,
        description="[-] MPC_XY_VEL_D_ACC, horizontal velocity D gain on the velocity's "
        f"derivative (m/s^2 per m/s^2); default 0.2 ({PX4_PARAMETERS})",
    )
    z_vel_p_acc: float = Field(
        4.0,
        gt=0.0,
        description=f"[1/s] MPC_Z_VEL_P_ACC, vertical velocity P gain; default 4.0 "
        f"({PX4_PARAMETERS})",
    )
    z_vel_i_acc: float = Field(
        2.0,
        ge=0.0,
        description=f"[1/s^2] MPC_Z_VEL_I_ACC, vertical velocity I gain; default 2.0 "
        f"({PX4_PARAMETERS})",
    )
    z_vel_d_acc: float = Field(
        0.0,
        ge=0.0,
        description=f"[-] MPC_Z_VEL_D_ACC, vertical velocity D gain; default 0.0 "
        f"({PX4_PARAMETERS})",
    )
    xy_vel_max: float = Field(
        12.0,
        gt=0.0,
        description=f"[m/s] MPC_XY_VEL_MAX, the horizontal velocity setpoint is clipped to it; "
        f"default 12 ({PX4_PARAMETERS})",
    )
    z_vel_max_up: float = Field(
        3.0,
        gt=0.0,
        description=f"[m/s] MPC_Z_VEL_MAX_UP, largest climb setpoint; default 3 ({PX4_PARAMETERS})",
    )
    z_vel_max_dn: float = Field(
        1.5,
        gt=0.0,
        description=f"[m/s] MPC_Z_VEL_MAX_DN, largest descent setpoint; default 1.5 "
        f"({PX4_PARAMETERS})",
    )
    tiltmax_air_deg: float = Field(
        45.0,
        gt=0.0,
        lt=90.0,
        description=f"[deg] MPC_TILTMAX_AIR, largest tilt of the thrust vector; default 45 "
        f"({PX4_PARAMETERS})",
    )
    thr_min: float = Field(
        0.12,
        ge=0.0,
        lt=1.0,
        description="[-] MPC_THR_MIN, smallest collective thrust, a fraction of the rotors' "
        f"full thrust; default 0.12 ({PX4_PARAMETERS})",
    )
    thr_max: float = Field(
        1.0,
        gt=0.0,
        le=1.0,
        description="[-] MPC_THR_MAX, largest collective thrust, a fraction of the rotors' full "
        f"thrust; default 1.0 ({PX4_PARAMETERS})",
    )
    thr_xy_marg: float = Field(
        0.3,
        ge=0.0,
        le=0.5,
        description="[-] MPC_THR_XY_MARG, thrust kept for horizontal control when the vertical "
        f"thrust has priority, a fraction of full thrust; default 0.3 ({PX4_PARAMETERS})",
    )
    thr_hover: float | None = Field(
        None,
        gt=0.0,
        lt=1.0,
        description="[-] MPC_THR_HOVER, the hover thrust the controller assumes, a fraction of "
        "full thrust; None: the plant's true m g / full thrust, what PX4's hover thrust "
        f"estimator (MPC_USE_HTE, on by default) converges to; PX4's fixed default is 0.5 "
        f"({PX4_PARAMETERS})",
    )
    rate: float = Field(
        100.0,
        gt=0.0,
        description="[Hz] the velocity controller's rate; assumed: PX4 runs it on every local "
        "position estimate, 100 Hz or faster; it must not exceed 1 / uav.plant_dt",
    )

    horizontal_response_time: float = Field(
        0.64,
        gt=0.0,
        le=5.0,
        description="[s] what the autopilot is told of this loop's horizontal response: its "
        "equivalent first-order lag with these gains on ChaseConfig.uav's plant, measured "
        "(curvitrack.sim.step_test.measure_response_times: steps of +-1 m/s, least-squares "
        "delay-free lag; docs/simulator.md, 'Vehicle interfaces'); re-measure it after "
        "changing the gains or the plant. (1 + K_D) / K_P = 0.67 s is the ideal-attitude value",
    )
    vertical_response_time: float = Field(
        0.23,
        gt=0.0,
        le=5.0,
        description="[s] the same for the vertical response (1 / K_P = 0.25 s with ideal "
        "thrust; the integral term makes the response faster at first)",
    )
    command_delay: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="[s] the horizontal command delay the autopilot is told (0: the response "
        "times above are delay-free equivalent lags); with a lag-and-delay fit per axis "
        "(identify-vehicle, curvitrack.sim.step_test.identify_response) the horizontal delay",
    )
    vertical_command_delay: float | None = Field(
        None,
        ge=0.0,
        le=1.0,
        description="[s] the vertical command delay the autopilot is told; None: command_delay",
    )

    @model_validator(mode="after")
    def _thrust_range(self) -> Px4VelocityConfig:
        if self.thr_min >= self.thr_max:
            raise ValueError(f"thr_min {self.thr_min} must be below thr_max {self.thr_max}")
        if self.thr_xy_marg >= self.thr_max:
            raise ValueError(f"thr_xy_marg {self.thr_xy_marg} must be below thr_max {self.thr_max}")
        return self

    @property
    def tan_tilt(self) -> float:
        """tan(MPC_TILTMAX_AIR)."""
        return math.tan(math.radians(self.tiltmax_air_deg))
