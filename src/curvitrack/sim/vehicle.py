"""What the simulated world needs of a UAV: the :class:`SimulatedVehicle` protocol.

The chase world (:class:`~curvitrack.sim.chase_world.ChaseWorld`) steps one vehicle behind this
interface; which one is ``ChaseConfig.vehicle_interface`` (docs/mission.md, "Vehicle
interfaces"). A vehicle takes the autopilot's command (a world-frame velocity and heading rate,
and the plan's full-state sample for vehicles that track one), advances its own dynamics to a
later time, and reports its true state. World frame ENU, SI units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.checks import as_finite
from curvitrack.configbase import require_finite
from curvitrack.control.plan import PlanSample


@dataclass(frozen=True)
class VehicleStart:
    """Where a simulated UAV starts, world ENU: ``position`` [m] (3,), ``heading`` [rad] and
    ``velocity`` [m/s] (3,), level (the plant vehicles at hover thrust). Checked when built:
    an :class:`~curvitrack.errors.InputError` names a value that is not finite or not (3,)."""

    position: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    heading: float = 0.0
    velocity: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        position = as_finite("start.position", self.position, (3,)).copy()
        velocity = as_finite("start.velocity", self.velocity, (3,)).copy()
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "velocity", velocity)
        object.__setattr__(self, "heading", require_finite("start.heading", self.heading))

    @classmethod
    def at(
        cls,
        position: ArrayLike = (0.0, 0.0, 0.0),
        heading: float = 0.0,
        velocity: ArrayLike = (0.0, 0.0, 0.0),
    ) -> VehicleStart:
        """The start at ``position`` [m], ``heading`` [rad], moving at ``velocity`` [m/s]."""
        return cls(np.asarray(position, dtype=float), heading, np.asarray(velocity, dtype=float))


class SimulatedVehicle(Protocol):
    """A simulated UAV driven by the autopilot's commands (module docstring)."""

    @property
    def time(self) -> float:
        """The vehicle's simulated time [s]."""
        ...

    @property
    def position(self) -> NDArray[np.float64]:
        """(3,) position of the UAV's origin [m] (the landing gear is ``gear_height`` below)."""
        ...

    @property
    def velocity(self) -> NDArray[np.float64]:
        """(3,) velocity [m/s]."""
        ...

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3) attitude R_wb (body to world; body x forward, y left, z up)."""
        ...

    @property
    def body_rates(self) -> NDArray[np.float64]:
        """(3,) body angular rates [rad/s]."""
        ...

    def command(
        self,
        t: float,
        velocity: ArrayLike,
        heading_rate: float,
        reference: PlanSample | None = None,
    ) -> None:
        """The autopilot's command issued at ``t`` [s]: world velocity (3,) [m/s], heading rate
        [rad/s], and the plan's full-state sample (used by vehicles that track one)."""
        ...

    def advance(self, until_t: float) -> None:
        """Step the vehicle's dynamics to ``until_t`` [s], not before :attr:`time`."""
        ...

    def mpc_state(self) -> NDArray[np.float64]:
        """The true state (12,) in the MPC's layout (:class:`~curvitrack.control.uav_model.
        UavState`): positions, velocities, accelerations of x, y, z and the heading."""
        ...
