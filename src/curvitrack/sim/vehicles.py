"""The simulated UAV of a chase, by ``ChaseConfig.vehicle_interface`` (:func:`make_vehicle`),
and a snapshot of its state (:class:`VehicleSample`).

Each interface is one :class:`~curvitrack.sim.vehicle.SimulatedVehicle` (docs/simulator.md,
"Vehicle interfaces"): ``mrs`` the plant under the MRS-like inner loop
(:class:`~curvitrack.sim.uav_simulator.UAVSimulator`), ``velocity-lag`` the kinematic lag
(:class:`~curvitrack.sim.velocity_lag.VelocityLagVehicle`), ``px4-velocity`` the plant under
the PX4-style velocity loop (:class:`~curvitrack.sim.px4_velocity.Px4VelocityVehicle`),
``rotorpy`` rotorpy's plant and SE(3) controller (:class:`~curvitrack.sim.rotorpy_vehicle.
RotorpyVehicle`, the cross-check; rotorpy is imported only when it is built). A new
interface is one more branch of :func:`make_vehicle`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.errors import InputError
from curvitrack.sim.px4_velocity import Px4VelocityVehicle
from curvitrack.sim.rotorpy_vehicle import RotorpyVehicle
from curvitrack.sim.uav_simulator import UAVSimulator
from curvitrack.sim.vehicle import SimulatedVehicle, VehicleStart
from curvitrack.sim.vehicle_config import VEHICLE_INTERFACES
from curvitrack.sim.velocity_lag import VelocityLagVehicle

if TYPE_CHECKING:  # chase_config imports this module's users; only the type is needed here
    from curvitrack.sim.chase_config import ChaseConfig


@dataclass(frozen=True)
class VehicleSample:
    """A vehicle's true state at one time (copies; world ENU): position [m], rotation R_wb
    (body to world), velocity [m/s], body rates [rad/s] (what ``nav_msgs/Odometry`` carries)."""

    position: NDArray[np.float64]
    rotation: NDArray[np.float64]
    velocity: NDArray[np.float64]
    body_rates: NDArray[np.float64]

    @classmethod
    def of(cls, vehicle: SimulatedVehicle) -> VehicleSample:
        return cls(vehicle.position, vehicle.rotation, vehicle.velocity, vehicle.body_rates)


def make_vehicle(
    config: ChaseConfig, position: ArrayLike, heading: float, velocity: ArrayLike
) -> SimulatedVehicle:
    """The UAV of ``config.vehicle_interface`` at ``position`` [m] (3,), ``heading`` [rad],
    moving at ``velocity`` [m/s] (3,), world ENU."""
    interface = config.vehicle_interface
    start = VehicleStart.at(position, heading, velocity)
    if interface == "mrs":
        return UAVSimulator(config.uav, config.mpc.constraints, start)
    if interface == "velocity-lag":
        gravity = config.uav.quadrotor.gravity
        return VelocityLagVehicle(config.velocity_lag, gravity, start)
    if interface == "px4-velocity":
        return Px4VelocityVehicle(config.px4_velocity, config.uav, start)
    if interface == "rotorpy":
        return RotorpyVehicle(config.uav, config.rotorpy, start)
    raise InputError(
        f"vehicle_interface: unknown {interface!r}; valid: {', '.join(VEHICLE_INTERFACES)}"
    )
