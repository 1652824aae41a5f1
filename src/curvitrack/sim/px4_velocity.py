"""The ``px4-velocity`` vehicle: the rigid-body plant under a PX4-style multicopter velocity
controller (:class:`Px4VelocityVehicle`, a :class:`~curvitrack.sim.vehicle.SimulatedVehicle`).

What an offboard velocity setpoint does on PX4 (PX4's controller diagrams page,
https://docs.px4.io/main/en/flight_stack/controller_diagrams.html, and the parameter reference,
https://docs.px4.io/main/en/advanced_config/parameter_reference; written from those
descriptions, not from PX4's code). At the controller's rate:

1. the velocity setpoint is limited (MPC_XY_VEL_MAX on the horizontal norm, MPC_Z_VEL_MAX_UP /
   _DN), and a PID per axis gives the acceleration setpoint
   a_sp = K_P e_v + K_I int(e_v) - K_D dv/dt (horizontal and vertical gains MPC_XY_VEL_*_ACC,
   MPC_Z_VEL_*_ACC; the D term acts on the measured acceleration, so a setpoint step does not
   kick it), with anti-windup by clamping (an axis whose thrust was cut stops integrating the
   error that pushes it further);
2. the acceleration becomes a thrust vector in fractions of full thrust, MPC_THR_HOVER / g per
   m/s^2 with gravity added: vertical first (within MPC_THR_MIN, MPC_THR_MAX, keeping
   MPC_THR_XY_MARG for the horizontal), then the horizontal within the tilt limit
   MPC_TILTMAX_AIR and the thrust left over. The thrust vector points along the whole
   acceleration setpoint (PX4's MPC_ACC_DECOUPLE, on by default, instead tilts for the
   horizontal part alone; at the chase's small vertical accelerations the two differ by
   a_z / g of the horizontal acceleration);
3. the yaw setpoint integrates the yaw-rate command, and the attitude that points body z along
   the thrust with that yaw is tracked by the SE(3) controller's attitude stage with the yaw
   rate as feed-forward (:func:`~curvitrack.sim.uav_kernels.attitude_control`; its gains and
   rate limits ``ChaseConfig.uav.controller``), the rate loop and the X mixer, every plant step.

The parameters are :class:`~curvitrack.sim.vehicle_config.Px4VelocityConfig` (PX4's defaults);
the plant is ``UAVSimConfig.quadrotor`` at ``plant_dt``. The plan's full-state reference is not
used: an offboard velocity setpoint carries none. World frame ENU, SI units (PX4 itself works in
NED; only the signs differ).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from curvitrack.control.plan import PlanSample
from curvitrack.errors import InputError
from curvitrack.sim.inner_loop import store_command
from curvitrack.sim.plant_vehicle import PlantVehicle
from curvitrack.sim.quadrotor import Quadrotor
from curvitrack.sim.quadrotor_config import UAVSimConfig
from curvitrack.sim.uav_kernels import (
    LOOP_LAST_CONTROL,
    LOOP_NEXT_CONTROL,
    LOOP_REFERENCE_TIME,
    PX4_SIZE,
    ControllerParameters,
    MixerParameters,
    Px4LoopParameters,
    Px4Parameters,
    advance_px4,
    as_record,
)
from curvitrack.sim.vehicle import VehicleStart
from curvitrack.sim.vehicle_config import Px4VelocityConfig


class Px4VelocityVehicle(PlantVehicle):
    """The plant flown by the PX4-style velocity loop (module docstring).

    Args:
        px4: the velocity controller's parameters (PX4's defaults).
        uav: the plant, the attitude stage's gains and limits, the rate loop, ``plant_dt``.
        start: where it starts (at hover thrust; its heading the first yaw setpoint).

    Raises:
        InputError: the controller's period is shorter than the plant step.
    """

    def __init__(
        self,
        px4: Px4VelocityConfig | None = None,
        uav: UAVSimConfig | None = None,
        start: VehicleStart | None = None,
    ) -> None:
        self.px4 = px4 or Px4VelocityConfig()
        self.config = uav or UAVSimConfig()
        period = 1.0 / self.px4.rate
        if period < self.config.plant_dt:
            raise InputError(
                f"px4_velocity.rate {self.px4.rate:g} Hz is faster than the plant step "
                f"uav.plant_dt {self.config.plant_dt:g} s"
            )
        q, c = self.config.quadrotor, self.config.controller
        at = start or VehicleStart()
        self.quadrotor = Quadrotor(q, at.position, at.heading, at.velocity)
        self.parameters = Px4LoopParameters(
            Px4Parameters.of(self.px4, q),
            ControllerParameters.of(c, q),
            MixerParameters.of(c, q),
            period,
        )
        #: the same as a record (:func:`~curvitrack.sim.uav_kernels.as_record`)
        self.record = as_record(self.parameters)
        #: the ``LOOP_*`` + ``PX4_*`` state array the kernels step
        self.array = np.zeros(PX4_SIZE)
        self.array[LOOP_NEXT_CONTROL] = -math.inf
        self.array[[LOOP_LAST_CONTROL, LOOP_REFERENCE_TIME]] = math.nan

    def command(
        self,
        t: float,
        velocity: ArrayLike,
        heading_rate: float,
        reference: PlanSample | None = None,
    ) -> None:
        """The velocity setpoint from ``t`` [s] on: world velocity [m/s] (3,), yaw rate
        [rad/s]; held until the next one (``reference`` is not used)."""
        store_command(self.array, t, velocity, heading_rate)

    def advance(self, until_t: float) -> None:
        """Step plant and controller until ``until_t`` [s] (a last shorter step lands on it).

        Raises:
            InputError: ``until_t`` not finite or before :attr:`time`; rotor commands that stop
                being finite (the plant stops before that step).
        """
        until_t = self.checked_until(until_t)
        quad = self.quadrotor
        if not advance_px4(
            quad.array, quad.record, self.array, self.record, self.config.plant_dt, until_t
        ):
            raise InputError(f"the PX4 loop's rotor commands are not finite at t = {quad.time} s")
